%YAML:1.0
A.b: "text with # hash"
A.c: -1e-3
A.d: true
A.e: [1, 2, 3]
