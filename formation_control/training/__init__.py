"""DDPG training (needs torch): environment, replay buffer, networks, the loop, ONNX export."""
