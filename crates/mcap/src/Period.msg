# One control period of a pivot run, as log.csv records it (SI units, base frame).
std_msgs/Header header
# Simulated time at the period's start (s).
float64 t_s
# Task scales (1 = met) and statuses: met, scaled, conflict or infeasible.
float64 scale_rcm
string status_rcm
float64 scale_tip
string status_tip
# Joints (0-based, chain order) commanded at a bound of their box.
uint32[] saturated
# The controller's model RCM error (m) and the shaft length beyond the RCM point (m).
float64 rcm_error_m
float64 insertion_depth_m
# Angle between the commanded and achieved tip velocities (rad).
float64 deviation_rad
bool estop
bool held
bool rcm_lost
bool insertion_limited
# The box in force: rad/s or m/s (rad/s^2 or m/s^2 at acceleration level); inf: unbounded.
float64[] box_lo
float64[] box_hi
# Physics plant only (NaN on the ideal plant): the cannula's centre to the shaft axis (m),
# the shaft beyond it (m), the robot-cannula contact force (N), the cannula's travel (m).
float64 rcm_measured_m
float64 port_depth_m
float64 contact_force_n
float64 trocar_displacement_m
