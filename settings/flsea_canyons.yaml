%YAML:1.0
# seamesh settings for FLSea-VI "canyons" dives (Randall et al. 2023), 968x608.
# Depth comes as float32 metres (depth/<ts>_SeaErra_abs_depth.tif), so
# DepthMapFactor is not used. The scene is 1-10 m away.
Camera.fx: 1175.3913
Camera.fy: 1174.2805
Camera.cx: 466.2595
Camera.cy: 271.2117
Camera.k1: -0.13280
Camera.k2: 0.09799
Camera.p1: -0.0047312
Camera.p2: 0.00071324
Camera.k3: 0.0
Camera.width: 968
Camera.height: 608
Camera.fps: 10.0
# A virtual baseline for the close/far split (ORB-SLAM2 convention)
Camera.bf: 80.0
Camera.RGB: 1
# Close points: depth < ThDepth * bf / fx = 100 * 80 / 1175.4 = 6.8 m
ThDepth: 100.0
ORBextractor.nFeatures: 1500
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
Dataset.format: "flsea"
