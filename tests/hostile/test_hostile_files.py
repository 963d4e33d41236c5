"""Hostile files, built at test time from the samples: each is refused with exit 1 and one line
naming it (or read, where the case says so), within the memory and CPU bounds, and nothing in
its folder is written or changed."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from _tool import (
    SAMPLES,
    assert_refused,
    assert_refused_cleanly,
    big_bvh,
    chain_amc,
    chain_asf,
    run,
    state,
)

from mocapgeo.io import dumps, load

HUGE = "9" * 5001            # beyond Python's 4,300-digit limit of int()


@pytest.fixture()
def lib(tmp_path):
    """A folder with the ASF/AMC samples and 16_15 as BVH."""
    for f in SAMPLES.iterdir():
        if f.suffix in (".asf", ".amc"):
            shutil.copy(f, tmp_path / f.name)
    (tmp_path / "walk.bvh").write_text(dumps(load(str(SAMPLES / "16_15.amc")), "bvh"))
    return tmp_path


def _replace_once(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


# -- files that are not files ------------------------------------------------------------------

def test_a_fifo_named_bvh_is_refused_not_waited_on(lib):
    os.mkfifo(lib / "pipe.bvh")
    assert_refused_cleanly(lib, ["info", "pipe.bvh"], ["pipe.bvh", "not a regular file"])


def test_a_folder_holding_a_fifo_refuses_it_and_reads_the_rest_with_keep_going(lib):
    os.mkfifo(lib / "pipe.bvh")
    before = state(lib)
    r = run("info", "--keep-going", ".", cwd=lib)
    err = r.stderr.decode()
    assert r.returncode == 1 and "Traceback" not in err
    assert "pipe.bvh: not a regular file" in err
    assert b"walk.bvh" in r.stdout and b"16_15.amc" in r.stdout
    assert state(lib) == before


def test_a_bvh_linked_to_dev_zero_is_refused(lib):
    os.symlink("/dev/zero", lib / "zero.bvh")
    assert_refused_cleanly(lib, ["info", "zero.bvh"], ["zero.bvh", "not a regular file"])


def test_an_amc_whose_skeleton_is_a_fifo_is_refused(lib):
    (lib / "16.asf").unlink()
    os.mkfifo(lib / "16.asf")
    assert_refused_cleanly(lib, ["info", "16_15.amc"], ["16.asf"])


# -- numbers too long for int() -----------------------------------------------------------------

def _first_frame_line(text: str) -> str:
    for line in text.splitlines(keepends=True):
        if line.strip() == "1":
            return line
    raise AssertionError("no frame 1")


@pytest.mark.parametrize("case", ["amc_frame", "bvh_frames", "bvh_channels", "asf_id"])
def test_a_5001_digit_integer_is_a_one_line_error(lib, case):
    if case == "amc_frame":
        amc = (lib / "16_15.amc").read_text()
        (lib / "16_15.amc").write_text(_replace_once(amc, _first_frame_line(amc),
                                                     HUGE + "\n"))
        target, name = "16_15.amc", "16_15.amc"
    elif case == "asf_id":
        asf = (lib / "16.asf").read_text()
        (lib / "16.asf").write_text(_replace_once(asf, "id 1 ", f"id {HUGE} "))
        target, name = "16_15.amc", "16.asf"
    else:
        bvh = (lib / "walk.bvh").read_text()
        if case == "bvh_frames":
            bvh = _replace_once(bvh, "Frames: ", f"Frames: {HUGE}0")
        else:
            bvh = _replace_once(bvh, "CHANNELS 6", f"CHANNELS {HUGE}")
        (lib / "walk.bvh").write_text(bvh)
        target, name = "walk.bvh", "walk.bvh"
    line = assert_refused_cleanly(lib, ["info", target], [name, "too large"])
    assert HUGE not in line


def test_a_huge_frame_number_does_not_stop_a_keep_going_batch(lib):
    amc = (lib / "16_15.amc").read_text()
    (lib / "16_15.amc").write_text(_replace_once(amc, _first_frame_line(amc), HUGE + "\n"))
    r = run("info", "--keep-going", "16_15.amc", "16_01.amc", "walk.bvh", cwd=lib)
    err = r.stderr.decode()
    assert r.returncode == 1 and "Traceback" not in err and "16_15.amc" in err
    assert b"16_01.amc" in r.stdout and b"walk.bvh" in r.stdout


# -- text that is almost right ------------------------------------------------------------------

@pytest.mark.parametrize("name", ["16_15.amc", "16.asf", "walk.bvh"])
def test_a_utf8_byte_order_mark_is_accepted(lib, name):
    before = run("info", "--json", "16_15.amc" if name != "walk.bvh" else name, cwd=lib)
    path = lib / name
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    after = run("info", "--json", "16_15.amc" if name != "walk.bvh" else name, cwd=lib)
    assert after.returncode == 0, after.stderr.decode()
    assert json.loads(after.stdout) == json.loads(before.stdout)


@pytest.mark.parametrize("frame_time", ["5e-324", "1e308"])
def test_an_absurd_frame_time_is_refused_by_info_and_loopify(lib, frame_time):
    bvh = (lib / "walk.bvh").read_text()
    line = next(ln for ln in bvh.splitlines() if ln.startswith("Frame Time:"))
    (lib / "walk.bvh").write_text(bvh.replace(line, f"Frame Time: {frame_time}"))
    assert_refused_cleanly(lib, ["info", "--json", "walk.bvh"], ["walk.bvh", "Frame Time"])
    assert_refused_cleanly(lib, ["loopify", "walk.bvh", "-o", "loop.bvh"],
                           ["walk.bvh", "Frame Time"])


def test_info_json_is_strict_json(lib):
    r = run("info", "--json", "16_15.amc", "walk.bvh", cwd=lib)
    assert r.returncode == 0

    def refuse(token):
        raise AssertionError(f"non-strict JSON constant {token}")

    assert len(json.loads(r.stdout, parse_constant=refuse)) == 2


def test_joint_names_with_terminal_escapes_are_printed_escaped(lib):
    bvh = (lib / "walk.bvh").read_text()
    joint = next(ln.split()[1] for ln in bvh.splitlines() if ln.strip().startswith("JOINT"))
    (lib / "walk.bvh").write_text(bvh.replace(f"JOINT {joint}", f"JOINT {joint}\x1b]0;owned\x07"
                                              "\x1b[2J", 1))
    r = run("info", "-v", "walk.bvh", cwd=lib)
    assert r.returncode == 0, r.stderr.decode()
    assert b"\x1b" not in r.stdout and b"\x07" not in r.stdout
    assert f"{joint}\\x1b]0;owned\\x07\\x1b[2J".encode() in r.stdout


def test_a_control_character_in_a_file_name_is_a_one_line_error(lib):
    shutil.copy(lib / "16_15.amc", lib / "16_\x1b[31mred.amc")
    line = assert_refused_cleanly(lib, ["distance", "--metric", "l2", "16_01.amc",
                                        "16_\x1b[31mred.amc"], ["16_\\x1b[31mred.amc"])
    assert "\x1b" not in line


def test_stdout_on_a_full_device_is_a_one_line_error(lib):
    with open("/dev/full", "wb") as full:
        r = run("info", "16_15.amc", cwd=lib, stdout=full)
    assert_refused(r, ["cannot write the output", "No space left"])


# -- sizes --------------------------------------------------------------------------------------

#: bones of the chain ASF, joints of the big BVHs
CHAIN_BONES = 10_000
BVH_JOINTS = 20_000


def _chain_take(folder, n: int = CHAIN_BONES, axis: str = "0 0 0") -> None:
    """``chain.asf`` (n bones in one chain, each with this ``axis``) and ``chain_01.amc``
    (2 frames) in ``folder``."""
    (folder / "chain.asf").write_text(chain_asf(n, axis))
    (folder / "chain_01.amc").write_text(chain_amc(n, 2))


def test_a_10000_bone_chain_is_read_within_the_bounds(tmp_path):
    """The hierarchy check walks each bone once, so a long chain costs linear time."""
    _chain_take(tmp_path)
    r = run("info", "--json", "chain_01.amc", "--asf", "chain.asf", cwd=tmp_path)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    assert json.loads(r.stdout)[0]["n_joints"] == CHAIN_BONES + 1


@pytest.mark.parametrize("axis", ["0 0 0", "0 0 30"])
def test_a_10000_bone_chain_converts_to_bvh_within_the_bounds(tmp_path, axis):
    """Converting costs linear time (with an axis, as in CMU files, every joint's angles are
    re-expressed), and the written text stays linear in the joints (indentation stops
    growing)."""
    _chain_take(tmp_path, axis=axis)
    r = run("convert", "chain_01.amc", "-o", "chain.bvh", cwd=tmp_path)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    source, written = load(str(tmp_path / "chain_01.amc")), load(str(tmp_path / "chain.bvh"))
    assert written.skeleton.names == source.skeleton.names
    assert written.n_frames == source.n_frames


@pytest.mark.parametrize("shape", ["chain", "leaves"])
def test_a_20000_joint_bvh_is_read_and_converted_within_the_bounds(tmp_path, shape):
    (tmp_path / "big.bvh").write_text(big_bvh(BVH_JOINTS, shape, 2))
    r = run("info", "--json", "big.bvh", cwd=tmp_path)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    assert json.loads(r.stdout)[0]["n_joints"] == BVH_JOINTS
    r = run("convert", "big.bvh", "-o", "out.bvh", cwd=tmp_path)
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    source, written = load(str(tmp_path / "big.bvh")), load(str(tmp_path / "out.bvh"))
    assert written.skeleton.names == source.skeleton.names
    joints = written.skeleton.joints
    leaves = set(range(len(joints))) - {j.parent for j in joints}
    assert all(joints[i].end_site is not None for i in leaves)      # every leaf has an End Site
    assert written.n_frames == 2


def test_degree_values_under_angle_rad_are_read_with_a_warning(lib):
    asf = (lib / "16.asf").read_text()
    (lib / "16.asf").write_text(_replace_once(asf, "angle deg", "angle rad"))
    r = run("info", "16_15.amc", cwd=lib)
    err = r.stderr.decode()
    assert r.returncode == 0 and "Traceback" not in err
    (line,) = err.strip().splitlines()
    assert line.startswith("mocapgeo: warning: ") and "16.asf" in line and "degrees" in line
