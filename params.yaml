# DVC stage parameters. `experiment` picks src/surrogate/conf/experiment/<name>.yaml, the Hydra
# config the stages run with; the physics and plan themselves live in src/surrogate/conf/.
experiment: tpu95a
