"""`vpp-cell render`: a PNG on good input, exit 2 with a message on bad input."""

import pytest

from agents.cell.cli import main


def test_render_writes_a_png(tmp_path):
    out = tmp_path / "cell.png"
    assert main(["render", str(out), "--stand-in", "--view", "80", "40", "0.6"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert list(tmp_path.iterdir()) == [out]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["render", "x.jpg"], "must end in .png"),
        (["render", "x.png", "--view", "90", "45", "3.0"], "not reachable"),
        (["render", "x.png", "--config", "/nonexistent.yaml"], "does not exist"),
        (["render", "x.png", "--q", "1", "2"], "expected 6"),
    ],
)
def test_bad_arguments_exit_2_with_a_message(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
