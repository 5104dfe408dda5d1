"""The live status line (boundary/progress.py): drawn only on a terminal, erased before output."""
import io
import time

from bmfcp.boundary.progress import Status, elapsed, wanted


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_not_a_terminal_gets_nothing():
    s = io.StringIO()
    assert not wanted(s)
    with Status("x", stream=s) as st:
        st.phase("flying")
        time.sleep(0.05)
        st.clear()
    assert s.getvalue() == ""


def test_quiet_and_environment_switch_it_off(monkeypatch):
    assert wanted(_Tty())
    assert not wanted(_Tty(), quiet=True)
    monkeypatch.setenv("BMFCP_PROGRESS", "off")
    assert not wanted(_Tty())


def test_a_terminal_sees_each_phase_and_the_line_is_erased():
    s = _Tty()
    with Status("case", stream=s, interval_s=0.01) as st:
        st.phase("trimming")
        time.sleep(0.05)
        st.phase("flying 3 s of flight")
        time.sleep(0.05)
    out = s.getvalue()
    assert "case: trimming ... 0 s" in out and "case: flying 3 s of flight ... 0 s" in out
    # the last thing written blanks the line and returns the cursor: what follows starts clean
    last = out.rsplit("\r", 2)[-2]
    assert last.strip() == "" and out.endswith("\r")


def test_clear_blanks_a_longer_line_completely():
    s = _Tty()
    st = Status("a-long-label", stream=s)
    st.phase("a long phase text")
    st.clear()
    drawn = s.getvalue().split("\r")
    width = len("a-long-label: a long phase text ... 0 s")
    assert drawn[-2] == " " * width


def test_elapsed_reads_as_a_person_would():
    assert elapsed(4.3) == "4.3 s"
    assert elapsed(185) == "3 min 05 s"
