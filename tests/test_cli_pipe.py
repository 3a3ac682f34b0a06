"""The command line stops quietly when its reader goes away (``maggen ... | head``)."""
from __future__ import annotations

import subprocess
import sys


def test_closed_stdout_gives_no_traceback():
    code = "import sys; from maggen_cli.main import main; sys.exit(main(['scene', '--list']))"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before the command prints
    err = proc.stderr.read().decode()
    rc = proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert rc == 141


def test_open_stdout_still_prints():
    out = subprocess.run([sys.executable, "-c", "import sys; from maggen_cli.main import main; sys.exit(main(['scene', '--list']))"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "office" in out.stdout
