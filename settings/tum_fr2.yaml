%YAML:1.0
# seamesh settings for TUM RGB-D freiburg2 sequences (Kinect "fr2").
# ORB-SLAM2's TUM2.yaml reads unchanged; seamesh's own sections follow.
# Intrinsics and distortion from the TUM RGB-D benchmark (Sturm et al. 2012).

# Camera (pinhole + OpenCV rad-tan distortion, pixels)
Camera.fx: 520.908620
Camera.fy: 521.007327
Camera.cx: 325.141442
Camera.cy: 249.701764
Camera.k1: 0.231222
Camera.k2: -0.784899
Camera.p1: -0.003257
Camera.p2: -0.000105
Camera.k3: 0.917205
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
# Stereo baseline times fx (ORB-SLAM2 convention; 40 for Kinect), px*m
Camera.bf: 40.0
# 1: images are RGB (seamesh reads BGR from disk either way; kept for ORB-SLAM2 compatibility)
Camera.RGB: 1

# Close/far point threshold, in multiples of the baseline (depth < ThDepth * bf / fx is "close")
ThDepth: 40.0
# Raw 16-bit depth value per metre
DepthMapFactor: 5208.0

# Rolling shutter of the Kinect colour camera: row-to-row delay, seconds
# (3e-5 s/row = 14 ms readout for 480 rows). Estimated on fr1/rpy and
# confirmed by playing it backwards (the best value flips sign); the ATE with
# and without it is in docs/results.md. 0 = global shutter.
# Calibrate it for other cameras.
Camera.rolling_shutter_line_s: 3.0e-5

# ORB extractor
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
