# TrajectoryPlannerConfig overrides for the real vehicle (VOXL). Everything not listed
# keeps the defaults in components/trajectory/trajectory_planner.h (simulator values).
# Load: common::load_config_file<trajectory::TrajectoryPlannerConfig>(path)
limits:
  max_velocity_m_s: 1.0       # FALCON real-world limit (simulator: 2.0)
  max_acceleration_m_s2: 1.0  # (simulator: 3.0)
  max_yaw_rate_deg_s: 60.0    # (simulator: 90)
