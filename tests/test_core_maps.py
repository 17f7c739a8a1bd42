"""Map loaders: MovingAI, ASCII and PNG, on real and hand-drawn maps, and every way a map file can be bad."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sweepopt import GridMap, InstanceError, MapFormatError, load_map
from sweepopt.io.maps import parse_ascii, parse_movingai

DATA = Path(__file__).parent / "data"

# (height, width, free cells) as published with the MovingAI MAPF benchmark
REAL_MAPS = {
    "empty-8-8": (8, 8, 64),
    "maze-32-32-2": (32, 32, 666),
    "random-32-32-20": (32, 32, 819),
    "warehouse-10-20-10-2-1": (63, 161, 5699),
    "den520d": (257, 256, 28178),
    "Berlin_1_256": (256, 256, 47540),
}


# -- known answers ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(REAL_MAPS))
def test_real_movingai_maps_have_published_shape_and_free_count(maps_dir, name):
    grid = load_map(maps_dir / f"{name}.map")
    h, w, free = REAL_MAPS[name]
    assert grid.shape == (h, w)
    assert grid.n_free == free
    assert grid.name == name
    assert grid.source == str(maps_dir / f"{name}.map")


def test_movingai_characters_free_and_blocked():
    grid = load_map(DATA / "tiny.map")
    # .G@T / S.O. / W...
    expected = np.array([[0, 0, 1, 1], [0, 0, 1, 0], [1, 0, 0, 0]], bool)
    np.testing.assert_array_equal(grid.obstacles, expected)


def test_ascii_map_ignores_comments_and_blank_lines():
    grid = load_map(DATA / "rooms.txt")
    assert grid.shape == (4, 11)
    assert grid.n_free == 44 - 3
    assert grid.obstacles[:, 5].tolist() == [True, True, False, True]


def test_parse_ascii_and_movingai_from_text():
    np.testing.assert_array_equal(parse_ascii(".#\n#.\n"), [[False, True], [True, False]])
    obs = parse_movingai("type octile\nheight 1\nwidth 3\nmap\n.@.\n")
    np.testing.assert_array_equal(obs, [[False, True, False]])


def test_png_map_dark_pixels_are_obstacles(tmp_path):
    import matplotlib.pyplot as plt

    img = np.ones((5, 7))
    img[1, 2] = img[3, 0] = img[4, 6] = 0.0
    img[2, 3] = 0.3  # dark grey: an obstacle
    img[0, 0] = 0.7  # light grey: free
    path = tmp_path / "m.png"
    plt.imsave(path, img, cmap="gray", vmin=0.0, vmax=1.0)
    grid = load_map(path)
    assert grid.shape == (5, 7)
    expected = np.zeros((5, 7), bool)
    expected[1, 2] = expected[3, 0] = expected[4, 6] = expected[2, 3] = True
    np.testing.assert_array_equal(grid.obstacles, expected)


def test_png_rgba_transparent_pixels_are_free(tmp_path):
    import matplotlib.pyplot as plt

    rgba = np.zeros((2, 2, 4))  # black everywhere
    rgba[..., 3] = 1.0
    rgba[0, 1, 3] = 0.0  # transparent black: free
    path = tmp_path / "t.png"
    plt.imsave(path, rgba)
    grid = load_map(path)
    assert grid.obstacles.tolist() == [[True, False], [True, True]]


def test_grid_is_read_only_and_knows_its_cells():
    grid = GridMap(np.array([[0, 1, 0], [0, 0, 0]], bool))
    with pytest.raises(ValueError):
        grid.obstacles[0, 0] = True
    assert grid.neighbours((1, 1)) == [(1, 2), (1, 0)]  # clockwise from up; (0, 1) is an obstacle
    assert grid.is_free((0, 0)) and not grid.is_free((0, 1)) and not grid.is_free((5, 0))
    assert grid.move_cost((0, 0), (1, 0)) == 1.0


def test_weighted_grid_move_cost_is_mean_of_weights():
    grid = GridMap(np.zeros((1, 2), bool), weights=np.array([[1.0, 3.0]]))
    assert grid.move_cost((0, 0), (0, 1)) == 2.0


# -- errors ----------------------------------------------------------------------------------------
def test_ragged_ascii_map_names_the_row():
    with pytest.raises(MapFormatError, match=r"ragged.txt:2: row 1 has 3 characters, expected 4"):
        load_map(DATA / "ragged.txt")


def test_unknown_character_names_row_and_column():
    with pytest.raises(MapFormatError, match=r"unknown character 'x' at row 1, column 1"):
        load_map(DATA / "badchar.txt")


def test_movingai_unknown_character_names_row_and_column():
    with pytest.raises(MapFormatError, match=r"unknown character '#' at row 0, column 2"):
        parse_movingai("type octile\nheight 1\nwidth 3\nmap\n..#\n")


def test_movingai_without_map_line_is_rejected():
    with pytest.raises(MapFormatError, match="no 'map' line"):
        load_map(DATA / "noheader.map")


def test_movingai_header_lacking_height():
    with pytest.raises(MapFormatError, match="lacks 'height'"):
        parse_movingai("type octile\nwidth 2\nmap\n..\n")


def test_movingai_height_mismatch():
    with pytest.raises(MapFormatError, match="height 3, file has 2 map rows"):
        parse_movingai("type octile\nheight 3\nwidth 2\nmap\n..\n..\n")


def test_movingai_width_mismatch():
    with pytest.raises(MapFormatError, match="width 3, rows have 2"):
        parse_movingai("type octile\nheight 1\nwidth 3\nmap\n..\n")


def test_missing_map_file(tmp_path):
    with pytest.raises(InstanceError, match="map file not found"):
        load_map(tmp_path / "nope.map")


def test_folder_is_not_a_map(tmp_path):
    with pytest.raises(InstanceError, match="is a folder"):
        load_map(tmp_path)


def test_map_with_no_free_cell():
    with pytest.raises(InstanceError, match="has no free cell"):
        load_map(DATA / "allwall.txt")


def test_empty_map_file(tmp_path):
    p = tmp_path / "empty.txt"
    p.write_text("; nothing here\n\n")
    with pytest.raises(MapFormatError, match="no map rows"):
        load_map(p)


def test_binary_file_is_not_a_text_map(tmp_path):
    p = tmp_path / "junk.txt"
    p.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(MapFormatError, match="not a text map"):
        load_map(p)


def test_corrupt_png(tmp_path):
    p = tmp_path / "bad.png"
    p.write_bytes(b"not a png at all")
    with pytest.raises(MapFormatError, match="cannot read PNG"):
        load_map(p)


@pytest.mark.parametrize("obs, match", [
    (np.zeros(3, bool), "2-D"),
    (np.zeros((0, 3), bool), "empty"),
    (np.ones((2, 2), bool), "no free cell"),
])
def test_gridmap_rejects_bad_arrays(obs, match):
    with pytest.raises(InstanceError, match=match):
        GridMap(obs)


def test_gridmap_rejects_bad_weights():
    with pytest.raises(InstanceError, match="weights shape"):
        GridMap(np.zeros((2, 2), bool), weights=np.ones((3, 2)))
    with pytest.raises(InstanceError, match="finite and positive"):
        GridMap(np.zeros((1, 2), bool), weights=np.array([[1.0, 0.0]]))


def test_ascii_error_line_numbers_count_skipped_lines():
    # rows on lines 2, 4 and 6 (a comment and blank lines in between): the bad row is on line 6
    with pytest.raises(MapFormatError, match=r"<map>:6: row 2 has 2 characters"):
        parse_ascii("; c\n...\n\n...\n; more\n..\n")
    with pytest.raises(MapFormatError, match=r"<map>:4: unknown character '\?' at row 1, column 0"):
        parse_ascii("...\n\n; c\n?..\n")
