"""Hand design study and grasp datasets (no rclpy): hand variants x objects -> planned grasps -> Parquet.

See :mod:`handgrasp_ros.study.run` (tasks, engines, resume), :mod:`handgrasp_ros.study.columns`
(the dataset's columns) and :mod:`handgrasp_ros.study.report` (card, summary, figure).
"""

from handgrasp_ros.study.columns import COLUMN_NAMES, COLUMNS
from handgrasp_ros.study.run import (
    ENGINES,
    StudyResult,
    StudyTask,
    make_tasks,
    pair_seed,
    read_rows,
    run_study,
    run_task,
    warm_up,
)

__all__ = ["COLUMNS", "COLUMN_NAMES", "ENGINES", "StudyResult", "StudyTask", "make_tasks", "pair_seed", "read_rows",
           "run_study", "run_task", "warm_up"]
