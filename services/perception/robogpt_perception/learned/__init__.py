"""The `learned` backend's networks: a small segmentation U-Net and a small depth U-Net trained on
frames rendered by the built-in simulator (`robogpt_perception.learned.data`)."""
