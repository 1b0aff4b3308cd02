"""Analysis apart from control: what a lander can and cannot do (landability, misalignment and engine-out envelopes)."""
