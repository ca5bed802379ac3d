a: &a [1, *a]
focal_px: 1
