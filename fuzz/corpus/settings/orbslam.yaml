%YAML:1.0
# camera
Camera.fx: 517.306408
Camera.fy: 516.469215
Camera.cx: 318.643040
Camera.cy: 255.313989
Camera.k1: 0.262383
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
Camera.RGB: 1
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
Enhance.method: "physical"
Pipeline.realtime: 0
Mapping.texture_source: raw
