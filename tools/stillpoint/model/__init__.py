"""YOLO model tooling: check that this OpenCV computes a model correctly, export and rewrite."""
