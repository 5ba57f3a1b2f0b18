"""What the tests of user errors assert of a command's output: exit code 2 and one line on
stderr, no traceback, naming what the user must fix."""


def one_line(capsys, code: int, *patterns: str) -> str:
    """The command's stderr, asserted to be one line (no traceback) after exit code 2, holding
    every pattern."""
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for pattern in patterns:
        assert pattern in err, err
    return err
