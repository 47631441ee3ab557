"""Every class of bad input raises dimdem.InputError (a ValueError) with the command line's
one-line message, and the file, line and key it names."""

from __future__ import annotations

import pytest

import dimdem
from conftest import SMALL

# what each message must say (so that each case fails for the reason it is named for)
SAYS = {"unknown key": "frictio", "wrong type": "damping_ratio", "out of range": "friction",
        "unknown stage kind": "squash", "too many spheres": "capacity", "missing packing": "no-such-packing"}
# each case: the scene's text (after a valid [particles] table of two lines) and the line the
# error names (None when the message names another file or no line)
PARTICLES = "[particles]\ncount = 50\nradius_min = 0.5\nradius_max = 0.75\n"
STAGE = "[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n"
BAD_SCENES = {
    "unknown key": ("[material]\nfriction = 0.5\nfrictio = 0.5\n", 7),
    "wrong type": ("[numerics]\ndamping_ratio = \"a lot\"\n", 6),
    "out of range": ("[material]\nfriction = -1\n", 6),
    "unknown stage kind": ("[[stage]]\nkind = \"squash\"\n", None),
    "too many spheres": ("", 2),
    "missing packing": ("", None),
}
TEXTS = {
    "too many spheres": PARTICLES.replace("count = 50", "count = 100000000") + STAGE,
    "missing packing": "[particles]\npacking = \"no-such-packing.csv\"\ncell = [5.0, 5.0, 5.0]\n" + STAGE,
}


@pytest.mark.parametrize("case", list(BAD_SCENES))
def test_bad_scenes_raise_the_command_lines_message(tmp_path, cli, case):
    snippet, line = BAD_SCENES[case]
    text = TEXTS.get(case, PARTICLES + snippet)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    done = cli("run", path, "--out", tmp_path / "out", "--quiet", check=False)
    assert done.returncode == 2
    message = done.stderr.strip().splitlines()[-1]
    assert message.startswith("error: ")
    with pytest.raises(dimdem.InputError) as caught:
        dimdem.run(dimdem.Scene.load(path))
    e = caught.value
    assert isinstance(e, ValueError) and e.exit_code == 2
    assert "error: " + str(e) == message
    assert SAYS[case] in message
    assert e.file == str(path) or case == "missing packing"
    if line is not None:
        assert e.line == line
    # the same text given as a string names the file it is given
    with pytest.raises(dimdem.InputError) as again:
        dimdem.run(dimdem.Scene.from_toml(text, name="inline.toml", dir=tmp_path))
    assert str(again.value) == str(e).replace(str(path), "inline.toml")


def test_a_dict_scene_names_its_key_and_stage():
    d = dimdem.Scene.load(SMALL).to_dict()
    d["stage"][1]["strain_rat"] = 1e-4
    with pytest.raises(dimdem.InputError) as caught:
        dimdem.Scene.from_dict(d)
    assert caught.value.file == "<dict>"
    assert "strain_rat" in str(caught.value)
    with pytest.raises(dimdem.InputError, match="null"):
        dimdem.Scene.from_dict({"material": {"friction": None}})


def test_bad_calculator_input_raises_the_command_lines_message(cli):
    done = cli("units", "--density", "2500", "--youngs", "-1", "--r-min", "1e-3", check=False)
    assert done.returncode == 2
    with pytest.raises(dimdem.InputError) as caught:
        dimdem.units(density=2500, youngs=-1, r_min=1e-3)
    assert "error: " + str(caught.value) == done.stderr.strip()
    with pytest.raises(dimdem.InputError, match="give one"):
        dimdem.units(density=2500, youngs=1e9, r_min=1e-3, xi=0.1, alpha=3.0)


def test_a_missing_scene_file_is_bad_input(tmp_path):
    with pytest.raises(dimdem.InputError, match="cannot read"):
        dimdem.Scene.load(tmp_path / "absent.toml")
