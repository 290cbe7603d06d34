# DVC stage parameters. `experiment` picks conf/experiment/<name>.yaml, the Hydra config the
# stages run with; the physics and plan themselves live in conf/.
experiment: tpu95a
