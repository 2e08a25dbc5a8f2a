%YAML:1.0
# seamesh settings for TUM RGB-D freiburg3 sequences (Asus Xtion "fr3"; images already undistorted).
# ORB-SLAM2's TUM3.yaml reads unchanged; seamesh's own sections follow.
# Intrinsics and distortion from the TUM RGB-D benchmark (Sturm et al. 2012).

# Camera (pinhole + OpenCV rad-tan distortion, pixels)
Camera.fx: 535.4
Camera.fy: 539.2
Camera.cx: 320.1
Camera.cy: 247.6
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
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
DepthMapFactor: 5000.0

# ORB extractor
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
