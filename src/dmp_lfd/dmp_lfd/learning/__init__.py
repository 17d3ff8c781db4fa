"""Demonstration -> task: segmentation, clustering, DMP learning, parameters."""
