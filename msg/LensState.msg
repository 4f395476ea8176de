# Cine lens intrinsics at capture time and the depth of field they give (thin-lens model).
# All distances in metres from the camera; the aperture is an f-number.
std_msgs/Header header
float64 focal_length_m
float64 focus_distance_m
float64 aperture_fnum
# Near and far limits of the depth of field; far_limit_m is +inf past the hyperfocal distance.
float64 near_limit_m
float64 far_limit_m
float64 hyperfocal_m
