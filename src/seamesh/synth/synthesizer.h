#pragma once
// The synthetic sequence generator's entry point, under the name the demo
// command includes: SynthOptions (synth_options.h), SynthSequence and
// generate_sequence (sequence.h).
#include "seamesh/synth/sequence.h"
#include "seamesh/synth/synth_options.h"
