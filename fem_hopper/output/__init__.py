"""Writers: summary.json / summary.txt, fields (XDMF, VTU) and PNG figures."""
