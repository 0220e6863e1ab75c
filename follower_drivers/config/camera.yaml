# camera node (follower_drivers): 320x240 bgr8 frames on /camera/image_raw (paper section 5.3).
/**/camera:            # any namespace (a plain key only matches /camera)
  ros__parameters:
    backend: v4l2             # video (file) | v4l2 (webcam) | sim (set by sim_world)
    device: /dev/video0       # v4l2: device index (0) or path
    video_path: ''            # video: path of the file
    loop: true                # video: restart at the end of the file
    frame_rate: 15.0          # Hz, 0.1..120
    width: 320                # px, 16..4096
    height: 240               # px, 16..4096
    resize_mode: crop         # crop (centre-crop to 4:3 first) | stretch
    frame_id: camera_link       # header.frame_id of the images
    # v4l2 only (a video file or the simulator ignores them); applied at once when set.
    # Automatic exposure and white balance shift the ball's colour out of its HSV band.
    pixel_format: auto        # auto (MJPG, else YUYV, else the device's) | MJPG | YUYV | device
    auto_exposure: false      # false: fixed exposure
    exposure: -1.0            # device units (uvcvideo: 100 us); -1 = lock the current value
    auto_white_balance: false # false: fixed white balance
    wb_temperature: -1        # K, 1000..15000; -1 = lock the current value
