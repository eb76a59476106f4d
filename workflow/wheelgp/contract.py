"""The raw-run data contract (docs/architecture.md section 3): column names and shapes."""

AXES = ("x", "y", "z")
KINEMATIC_GROUPS = (
    "force",
    "torque",
    "coordinate",
    "velocity",
    "angular_velocity",
    "gravity",
)
#: The 18 kinematic columns, in the order of the thesis's Tables 3.1/3.2.
KINEMATIC_COLUMNS = tuple(f"{group}_{axis}" for group in KINEMATIC_GROUPS for axis in AXES)

HEIGHT_MAP_SIDE = 64
HEIGHT_MAP_SIZE = HEIGHT_MAP_SIDE * HEIGHT_MAP_SIDE
#: CSV / wide-Parquet layout of the 64 x 64 height map, row-major (x index outer).
HEIGHT_MAP_COLUMNS = tuple(f"hm_{i:04d}" for i in range(HEIGHT_MAP_SIZE))
#: Fast Parquet layout: one fixed-size-list column of 4096 float32 values per row.
HEIGHT_MAP_LIST_COLUMN = "height_map"
#: Physical side of the height-map patch, metres.
HEIGHT_MAP_EXTENT_M = 0.15

#: Rows per run in the thesis's data (0.5 s at 300 Hz + 1).
DEFAULT_ROWS_PER_RUN = 151

RUN_ID = "run_id"
STEP = "step"
TARGET = "force_x"
