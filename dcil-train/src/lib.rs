//! dcil-train: environments, demonstrations, SAC + HER + DCIL, and export (issues 3 and 4).
