%YAML:1.0
# seamesh settings for ICL-NUIM "TUM RGB-D compatible" archives (Handa et al. 2014).
# The dataset page gives fy = -480.0: that sign describes POV-Ray's y-up frame.
# The TUM-compatible PNGs are stored top row first, so the right pinhole model
# is fy = +480; seamesh takes |fy| anyway (with a warning) and reflects the
# published ground truth about the XZ plane (T' = S T S, S = diag(1,-1,1)) so
# that neither the map nor the trajectory is mirrored.
Camera.fx: 481.2
Camera.fy: 480.0
Camera.cx: 319.5
Camera.cy: 239.5
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
Camera.bf: 40.0
Camera.RGB: 1
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
Dataset.format: "icl"
