import pytest

from slamfd import cli


def test_no_command_prints_help_and_fails(capsys):
    assert cli.main([]) == cli.EXIT_ERROR
    assert "usage: slamfd" in capsys.readouterr().out


def test_unknown_command_is_rejected():
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2


def test_closed_pipe_is_not_an_error():
    import subprocess
    import sys

    # the reader of our output is gone before we write (as with `slamfd scenes | head -c 10`):
    # that must end quietly with exit 0, not with an error line
    proc = subprocess.Popen(
        [sys.executable, "-m", "slamfd.cli", "scenes"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 0, err
    assert "Broken pipe" not in err
