"""`crux calibrate hand-eye` on images the simulated cell renders of a ChArUco board from a known
mount (sim/charuco_views.py): the extrinsic is recovered within 1 mm and 0.5 deg and written
into the cell file, where only its two values' text changes."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from project import ROOT

from crux.cell_file import load_cell
from crux.hand_eye import Board, angle_between, write_hand_eye, write_views
from crux.problems import Problems, TreeInvalid
from sim.charuco_views import render_views
from skills.robot import Pose

CRUX = str(Path(sys.executable).parent / "crux")


@pytest.fixture(scope="module")
def capture(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Pose]:
    """A capture folder of 12 rendered views, and the camera's true pose on the flange."""
    board = Board()
    views, K, truth = render_views(board.image(), board.size, 12, seed=0)
    folder = tmp_path_factory.mktemp("views")
    write_views(folder, [v.rgb for v in views], [v.flange for v in views], K, board)
    return folder, truth


def calibrate(cell: Path, images: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CRUX, "calibrate", "hand-eye", "--cell", str(cell), "--images", str(images)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_recovers_the_mount_and_writes_it_into_the_cell(
    capture: tuple[Path, Pose], tmp_path: Path
) -> None:
    folder, truth = capture
    cell = tmp_path / "cell.yaml"
    shutil.copy(ROOT / "cells" / "fr3_example.yaml", cell)
    before = cell.read_text().splitlines()
    done = calibrate(cell, folder)
    assert done.returncode == 0, done.stderr
    assert "camera in the flange frame: position [" in done.stdout
    found = load_cell(cell, Problems())
    assert found is not None and found.camera is not None
    got = Pose(found.camera.hand_eye.position, found.camera.hand_eye.quaternion)
    assert np.linalg.norm(np.asarray(got.p) - truth.p) < 1e-3
    assert angle_between(got.rotation, truth.rotation) < 0.5
    after = cell.read_text().splitlines()
    changed = [i for i, (a, b) in enumerate(zip(before, after, strict=True)) if a != b]
    assert [before[i].split(":")[0].strip() for i in changed] == ["position", "quaternion"]
    assert all(after[i].split("[")[0] == before[i].split("[")[0] for i in changed)
    assert "# the camera's optical frame in the flange frame (calibrate)" in cell.read_text()


def test_too_few_views_and_a_bad_capture_file_exit_2(
    capture: tuple[Path, Pose], tmp_path: Path
) -> None:
    folder, _ = capture
    few = tmp_path / "few"
    shutil.copytree(folder, few)
    blank = np.zeros((64, 64, 3), np.uint8)
    for png in sorted(few.glob("*.png"))[:9]:  # views where the board is not found
        cv2.imwrite(str(png), blank)
    cell = ROOT / "cells" / "fr3_example.yaml"
    text = cell.read_text()
    done = calibrate(cell, few)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"{few}: the board was found in 3 of 12 views: at least 5")
    (few / "views.yaml").write_text("K: [[1, 0, 0], [0, 1, 0]]\nviews: []\n")
    done = calibrate(cell, few)
    assert done.returncode == 2
    assert f"{few}/views.yaml:1:4: 'K.2': Field required" in done.stderr
    assert f"{few}/views.yaml:2:8: 'views': List should have at least 5 items" in done.stderr
    assert cell.read_text() == text  # nothing written


def test_the_values_must_be_flow_lists_to_be_replaced_in_place(tmp_path: Path) -> None:
    cell = tmp_path / "cell.yaml"
    cell.write_text(
        "cell: c\nbackend: fr3\nrobot: {host: 127.0.0.1}\ncamera:\n  serial: '1'\n"
        "  hand_eye:\n    position:\n      - 0\n      - 0\n      - 0\n"
        "    quaternion: [1, 0, 0, 0]\n"
    )
    with pytest.raises(TreeInvalid, match=r"cell.yaml:8:7: camera.hand_eye.position must be"):
        write_hand_eye(cell, Pose((0.01, 0.0, 0.02)))
