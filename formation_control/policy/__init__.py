"""Running trained policies without torch: the observer and the ONNX Runtime actor."""
