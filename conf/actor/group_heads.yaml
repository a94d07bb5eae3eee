# @package train.actor
# A trunk and one head per controller group (a1_softmix/heads.py), for issue 41's "depth per
# controller": `python -m a1_softmix.train +task=dash +actor=group_heads`. The paper's actor
# is [256, 128, 64] shared to the last layer; here [256, 128] is shared and each group gets
# its own last hidden layer(s), the torque head one deeper than the position head.
class_name: a1_softmix.heads:GroupHeadsModel
hidden_dims: null
trunk_dims: [256, 128]
head_dims:
  position: [64]
  torque: [64, 64]
