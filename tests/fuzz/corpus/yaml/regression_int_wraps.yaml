image_width: 4294968320
image_height: 768
focal_px: 731.2
cx: 512.
cy: 384.
baseline_m: 0.05
