"""Perception models trained by the project itself: box ops, backbone, RPN, AR-Net, data, training."""
