# ball_detector node (follower_perception): paper section 3.2, Fig. 2. Defaults of
# follower_core.detection.DetectorParams, tuned for a yellow ball in 320x240 frames
# (simulator ball BGR ~(0, 220, 240); real_video/yellow_ball_rolling.avi).
# Every value can be changed at run time (set_parameters); see docs/perception.md.
/**/ball_detector:     # any namespace (a plain key only matches /ball_detector)
  ros__parameters:
    h_min:            18      # lower hue, OpenCV 0..179 (deg/2); > h_max wraps around 180
    h_max:            32      # upper hue limit, OpenCV units 0..179 (deg/2)
    s_min:            180     # lower saturation limit, 0..255
    s_max:            255     # upper saturation limit, 0..255
    v_min:            50      # lower value (brightness) limit, 0..255
    v_max:            255     # upper value (brightness) limit, 0..255
    morph_kernel:     3       # side of the elliptical opening kernel in px, 1..31 (1 = off)
    close_kernel:     5       # side of the elliptical closing kernel in px, 1..31 (1 = off)
    median_ksize:     3       # median filter aperture in px, odd 1..31 (1 = off)
    blur_ksize:       9       # Gaussian blur kernel before Hough in px, odd 1..31
    blur_sigma:       2.0     # Gaussian blur sigma in px, 0.0..20.0 (0 = from the kernel size)
    hough_dp:         1.0     # HoughCircles accumulator resolution divisor, 1.0..4.0
    hough_min_dist:   20.0    # HoughCircles minimum distance between centres in px, 1.0..1000.0
    hough_param1:     100.0   # HoughCircles Canny high threshold, 1.0..255.0
    hough_param2:     14.0    # HoughCircles accumulator votes for a circle, 1.0..255.0
    min_radius:       2       # smallest ball radius in px, 1..1000
    max_radius:       130     # largest ball radius in px, 1..1000
    close_radius_px:  24.0    # px, radius above which the ball is close (red), 0..1000
    min_fill:         0.7     # fill 0.0..1.0 a clean blob needs for the sub-pixel refinement
    min_score:        0.3     # fill x outline 0.0..1.0 a candidate needs to be the ball
    min_outline:      0.5     # fraction 0.0..1.0 of the circle that must be a mask edge
    min_chroma:       0.0     # CIELAB chroma 0.0..180.0 a candidate's colour needs (0 = off)
    grow_hue_margin:  6       # hue units 0..90 a blob may grow by (highlight, shadow)
    grow_s_factor:    0.5     # grown band's lower saturation = s_min x this, 0.0..1.0
    grow_v_factor:    0.5     # grown band's lower value = v_min x this, 0.0..1.0
    surround_power:   12.0    # rank x (1 - in-band share around it)^this, >= 0.5x; 0.0..64.0
    outline_fit_radius: 6.0   # px, tracked searches: outline-fitted circle for blobs this thick
    max_candidates:   4       # blobs examined per frame, compact and set apart first, 1..64
    max_hough:        2       # blobs per frame that may be grown + get a Hough pass, 0..64
    frame_width:      320     # width in px frames are resized to, 16..4096 (x_angle range)
    frame_height:     240     # height in px frames are resized to, 16..4096
    confirm_frames:   2       # frames in a row a new ball must be seen before it is reported
    start_score:      0.45    # score 0.0..1.0 a new ball needs to be confirmed in confirm_frames
    weak_confirm_frames: 5    # frames in a row that confirm a new ball seen only weakly
    edge_start_score: 0.97    # score 0.0..1.0 a sighting cut by the frame edge needs to start one
    max_misses:       3       # frames without a sighting after which the track is dropped
    roi_scale:        3.0     # half side of the search region around the ball, in radii
    roi_min:          24      # px, smallest half side of the search region
    gate_scale:       3.0     # radii (+4 px) a sighting may move and still be the same ball
    radius_gate:      0.5     # fraction (+2 px) the radius may change and still be the same
    track:            true    # search around the last ball first, then the whole frame
    process_period:   0.002   # s between checks for a new frame (steady clock), read-only
