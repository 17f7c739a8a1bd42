"""Hand-drawn sweep maps shared by the sweep tests ('.' free, '#' obstacle)."""

# a hall that splits into two corridors; the left one (columns 0-2) ends in a dead end on row 3, the right
# one (columns 4-5) widens below row 4: the robot freed at the dead end goes back through the hall
DEAD_END = ["......####",
            "...#..####",
            "...#..####",
            "...#..####",
            "####..####",
            "####......",
            "####......"]

# a cell under an obstacle, reached by the line only from below: a pocket
POCKET = [".......",
          "..###..",
          "..#.#..",
          "......."]
