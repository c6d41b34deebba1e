# Preshape of the three-fingered PENN hand for one grasp.

float64 spread                   # spread angle of the two coupled fingers, radians (0 = parallel to the thumb)
float64 aperture                 # opening between opposing fingertips before enclosure, metres
float64 closing_width            # expected width between fingertips at contact, metres
