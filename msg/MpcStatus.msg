# The MPC's answer at one control tick.
std_msgs/Header header
# 'success', 'max_iterations', 'infeasible', 'failed' or 'fallback'.
string status
int32 iterations
# The NLP solver whose answer this is: 'ipopt' or 'fatrop' (on the fast path, 'ipopt' is a tick
# that Ipopt took over from fatrop); empty for a fallback.
string solved_by
# Wall-clock solve time (s).
float64 solve_time_s
# Value of each cost term at the first horizon step (NaN when the term is absent):
# J_DoF, J_im, J_p, J_f and their weighted total.
float64 cost_dof
float64 cost_im
float64 cost_p
float64 cost_f
float64 cost_total
# Any further cost terms, by name.
string[] extra_cost_names
float64[] extra_cost_values
