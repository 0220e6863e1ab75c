"""Device I/O of the real robot (gpiod lines, PWM sysfs, eQEP) and fakes of those devices."""
