"""Writers: summary.json / summary.txt (results), fields (XDMF, VTU, wall VTP), the 3-D
hopper (volume), the output frame (hopper or drawing coordinates) and figures (PNG + PDF)."""
