odometry_sd:
   scale_drift: 1.0000000000000000e-02
   heading_drift_deg_per_m: 5.0000000000000000e-01
