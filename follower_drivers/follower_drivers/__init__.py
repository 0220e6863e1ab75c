"""Driver nodes (camera, ultrasonic, motor_driver, odometry) and sim_world with mock backends."""
