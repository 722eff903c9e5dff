"""A JIT cache entry left half-written by an interrupted compilation does not poison later runs."""

import os
import time

import pytest

pytest.importorskip("dolfinx")

from fem_hopper import compat  # noqa: E402
from fem_hopper.errors import HopperError  # noqa: E402


def _ffcx_timeout(path):
    # the message FFCx's JIT raises after waiting for another compilation's module
    return TimeoutError("JIT compilation timed out, probably due to a failed previous compile. "
                        f"Try cleaning cache (e.g. remove {path}) or increase timeout option.")


def test_a_stale_c_file_is_removed_and_the_compilation_redone(tmp_path):
    stale = tmp_path / "libffcx_forms_0123.c"
    stale.write_text("/* interrupted */")
    old = time.time() - 2 * compat.STALE_JIT_SECONDS
    os.utime(stale, (old, old))
    calls = []

    def build():
        calls.append(stale.exists())
        if stale.exists():
            raise _ffcx_timeout(stale)
        return "compiled"

    assert compat.jit_call(build) == "compiled"
    assert calls == [True, False] and not stale.exists()


def test_a_young_c_file_is_waited_for_then_named(tmp_path):
    """Another process may be compiling: the file is kept, and after the wait the error
    is one line naming it."""
    young = tmp_path / "libffcx_forms_4567.c"
    young.write_text("/* being compiled */")
    calls = []

    def build():
        calls.append(1)
        raise _ffcx_timeout(young)

    with pytest.raises(HopperError, match=r"still waiting for .*libffcx_forms_4567\.c"):
        compat.jit_call(build, wait_seconds=0.0)
    assert young.exists() and len(calls) == 1


def test_other_timeouts_are_not_swallowed():
    def build():
        raise TimeoutError("something else")

    with pytest.raises(TimeoutError, match="something else"):
        compat.jit_call(build)
