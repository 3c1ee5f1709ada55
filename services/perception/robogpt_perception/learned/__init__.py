"""The `learned` backend's networks: a small segmentation U-Net and a small depth U-Net, trained and
evaluated on the frames given to them (`robogpt_perception.learned.data.FrameSet`; the CLI renders
them with the built-in simulator: the `robogpt` CLI's builders/perception_frames.py)."""
