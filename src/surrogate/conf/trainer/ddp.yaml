# Several GPUs on one machine: `python train.py +experiment=tpu95a trainer=ddp`
defaults:
  - cpu
  - _self_
accelerator: gpu
devices: -1
strategy: ddp
