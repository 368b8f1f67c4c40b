"""The damBreak set-up (cases/damBreak) as SPlisHSPlasH scene pieces, shared by the two
SPlisHSPlasH benchmarks: the tank as a static wall box (a volume-map boundary, SPlisHSPlasH's
default) and the water column as a fluid block. Lengths in metres."""

DOMAIN = (0.584, 0.584, 0.146)
COLUMN = (0.1461, 0.292, 0.146)


def wall_box(box_obj):
    """The tank: the unit box `box_obj` scaled to the domain, inverted so the fluid is inside."""
    return {
        "geometryFile": box_obj,
        "translation": [DOMAIN[0] / 2, DOMAIN[1] / 2, DOMAIN[2] / 2],
        "rotationAxis": [1, 0, 0],
        "rotationAngle": 0,
        "scale": list(DOMAIN),
        "isDynamic": False,
        "isWall": True,
        "mapInvert": True,
        "mapThickness": 0.0,
        "mapResolution": [40, 40, 10],
    }


def column(start):
    """The water column from corner `start` to COLUMN."""
    return {
        "denseMode": 0,
        "start": list(start),
        "end": list(COLUMN),
        "translation": [0, 0, 0],
        "scale": [1, 1, 1],
    }
