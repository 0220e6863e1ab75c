"""Ball detector node: HSV threshold, filters and HoughCircles on the camera stream (paper section
3.2).
"""
