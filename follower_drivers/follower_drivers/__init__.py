"""Camera, ultrasonic, motor and encoder-odometry driver nodes, with simulated (mock) hardware backends."""
