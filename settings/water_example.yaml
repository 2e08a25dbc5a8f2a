%YAML:1.0
# seamesh image enhancement (Enhance.*), every key at its default.
# Read by `seamesh run`, `demo`, `enhance` and by `map --enhance`; the keys go
# into a dataset's settings file (e.g. append this block to settings/tum_fr1.yaml)
# or the file is given alone to `seamesh enhance DATASET --settings FILE`.
# `--enhance` / `--method` on the command line override Enhance.method.
# Reference: src/seamesh/water/enhancer.h (EnhanceOptions) and README "### Enhancement".

# Back-end: physical (depth-aware, needs depth), classic (no depth), none,
# or onnx:FILE (an image-to-image ONNX network; reads no other Enhance.* key).
Enhance.method: "physical"

# --- shared by physical and classic: amortised estimation ---
# Re-estimate the water / colour statistics every K frames; frames in between
# cost one pass over the image.
Enhance.estimate_every: 10
# Weight of a new estimate in the running estimate, (0, 1]; 1 = no smoothing.
Enhance.smoothing: 0.3
# Estimation reads every n-th pixel in x and y (4: 160x120 of a VGA frame).
Enhance.estimate_stride: 4

# --- physical (Sea-thru style: backscatter from the darkest pixels per depth bin) ---
# Depth bins between the 2nd and 98th percentile of valid depth.
Enhance.depth_bins: 10
# Per-channel quantile of each bin taken as the backscatter sample.
Enhance.dark_quantile: 0.01
# Estimation frames whose bin statistics are pooled in the fit.
Enhance.pool_frames: 8
# Limits of the fitted attenuation beta, per metre of the depth given.
Enhance.beta_min: 0.01
Enhance.beta_max: 6.0
# Forward scatter in the direct-signal transmission: bounded (t (2 - t)^phi,
# phi = forward_scatter_share of the strongest gain in log, whatever the water;
# the gain cannot be told from the frames) or ratio (McGlamery's
# G = forward_scatter * the smallest direct attenuation, for a water measured
# elsewhere; 0 = none).
Enhance.forward_scatter_rule: "bounded"
Enhance.forward_scatter: 0.0
Enhance.forward_scatter_share: 0.0
# The direct signal's attenuation: shared (the backscatter's beta) or
# greyworld (slope of the bin means over depth; assumes reflectance does not
# change with range).
Enhance.direct_attenuation: "shared"
# The transmission where the inversion stops trusting the measurement: the
# Wiener knee (gain at most 1 / (2 min_transmission)), or with clamp a floor.
Enhance.min_transmission: 0.1
# Nearly extinct channels: wiener (towards the scene's mean colour) or clamp.
Enhance.inversion: clamp
# No restoration below this backscatter significance (rise of the fitted
# backscatter over the depth span / scatter of the darkest samples); full at
# twice it. 0 = always restore.
Enhance.water_evidence: 1.0
# Gain-aware spatial denoise in the inversion, [0, 1]: 0 = off (plain
# inversion); 1 = amplified noise is removed where the 7x7 statistics show
# no structure above the sensor noise (estimated from the frames); in between
# (1 - denoise) of the sensor's own noise is kept.
Enhance.denoise: 0.5
# Structure margins of the fine (pixel - 3x3 mean) and coarse (3x3 - 5x5 mean)
# detail bands, at high gain (1 at unit gain), >= 1. Fine: in sensor-noise
# variances of the 7x7 luma variance; coarse: the band's own 7x7 energy in
# units of its noise power.
Enhance.denoise_margin: 18.0
Enhance.denoise_margin_coarse: 9.0
# The tracker's grey image: each channel's gain capped at this sensor-noise
# gain (the restored value scaled down where it is above); the texture keeps
# the full gain. 0 = off: the tracker reads the enhanced luminance.
Enhance.track_noise_gain: 0.0
# The tracker's grey image chosen per 16 px region by the fine detail's
# signal-to-noise power ratio s: weight s / (s + track_snr) on the restored
# luminance, the rest on the raw one, its contrast gain at most
# track_snr_gain (and the restoration's), moved to the restored region means;
# weights smoothed over frames. 0 = off.
Enhance.track_snr: 0.0
Enhance.track_snr_smoothing: 0.5
Enhance.track_snr_gain: 8.0
# Strength of the grey-world white balance after the inversion, [0, 1].
Enhance.white_balance: 0.35

# --- classic (white balance, optional CLAHE) ---
# Each channel is stretched between this quantile and 1 - quantile.
Enhance.stretch_quantile: 0.01
# Cap on the per-channel stretch gain.
Enhance.max_gain: 2.0
# CLAHE clip limit on luminance (0 = off) and tiles per side.
Enhance.clahe_clip: 0.0
Enhance.clahe_tiles: 8
# The grey image the tracker is given: enhanced (the luminance of the
# enhanced image), luma (the raw frame's luminance through one slowly moving
# global contrast map), raw, or auto (enhanced; raw when Enhance.method is none).
Enhance.track_image: "auto"
# luma mode only: quantile of the luma mapped to the dark end (1 - it to the bright end).
Enhance.track_quantile: 0.005
# Cap of the global contrast gain of the tracker's luma.
Enhance.track_max_gain: 4.0
# Weight of a new estimate in the running contrast map, (0, 1].
Enhance.track_smoothing: 0.2
# Frames between estimates of the contrast map.
Enhance.track_every: 10
