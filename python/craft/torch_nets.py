"""CRAFT's networks in PyTorch, kept in parity with the C++ modules (models/*.h) under the same
state-dict names, so that the C++ weights (a bundle's named-tensor files, which torch.load reads
as dicts) load into them with strict=True.

The C++ modules are the source of truth: tests/models/test_act_python.cpp checks DETRVAE's
forward against the C++ Act, and `craft export --onnx` checks every mirror against the C++
forward of the exported weights before it writes an ONNX file (docs/export.md).

  DETRVAE    ACT / CACT (models/act.h), after tonyzhaozh/act detr_vae.py
  CwtCnn     the CWT+CNN estimator (models/cwt_cnn.h)
  SeqMlp     the seq-MLP baseline (models/seq_mlp.h)

Needs only torch (Debian's python3-torch), not the craft extension: it runs by path.
"""
import math

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F


class FrozenBatchNorm2d(nn.Module):
    def __init__(self, n):
        super().__init__()
        self.register_buffer("weight", torch.ones(n))
        self.register_buffer("bias", torch.zeros(n))
        self.register_buffer("running_mean", torch.zeros(n))
        self.register_buffer("running_var", torch.ones(n))

    def forward(self, x):
        scale = self.weight * (self.running_var + 1e-5).rsqrt()
        bias = self.bias - self.running_mean * scale
        return x * scale.reshape(1, -1, 1, 1) + bias.reshape(1, -1, 1, 1)


def norm2d(n, frozen):
    return FrozenBatchNorm2d(n) if frozen else nn.BatchNorm2d(n)


class BasicBlock(nn.Module):
    def __init__(self, cin, cout, stride, frozen):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = norm2d(cout, frozen)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = norm2d(cout, frozen)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False),
                                            norm2d(cout, frozen))

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (self.downsample(x) if self.downsample is not None else x))


class ResNet18Body(nn.Module):
    """torchvision resnet18 up to layer4 (IntermediateLayerGetter({'layer4': '0'}))."""

    def __init__(self, in_channels, frozen):
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, 64, 7, 2, 3, bias=False)
        self.bn1 = norm2d(64, frozen)
        self.maxpool = nn.MaxPool2d(3, 2, 1)

        def layer(cin, cout, stride):
            return nn.Sequential(BasicBlock(cin, cout, stride, frozen),
                                 BasicBlock(cout, cout, 1, frozen))

        self.layer1 = layer(64, 64, 1)
        self.layer2 = layer(64, 128, 2)
        self.layer3 = layer(128, 256, 2)
        self.layer4 = layer(256, 512, 2)

    def forward(self, x):
        x = self.maxpool(F.relu(self.bn1(self.conv1(x))))
        return self.layer4(self.layer3(self.layer2(self.layer1(x))))


def position_embedding_sine(feature, num_pos_feats, temperature=10000):
    """DETR PositionEmbeddingSine(normalize=True, scale=2*pi) as ACT's position_encoding.py."""
    not_mask = torch.ones_like(feature[0, [0]])
    y_embed = not_mask.cumsum(1, dtype=torch.float32)
    x_embed = not_mask.cumsum(2, dtype=torch.float32)
    eps, scale = 1e-6, 2 * math.pi
    y_embed = y_embed / (y_embed[:, -1:, :] + eps) * scale
    x_embed = x_embed / (x_embed[:, :, -1:] + eps) * scale
    dim_t = torch.arange(num_pos_feats, dtype=torch.float32, device=feature.device)
    dim_t = temperature ** (2 * (dim_t // 2) / num_pos_feats)
    pos_x = x_embed[:, :, :, None] / dim_t
    pos_y = y_embed[:, :, :, None] / dim_t
    pos_x = torch.stack((pos_x[:, :, :, 0::2].sin(), pos_x[:, :, :, 1::2].cos()), dim=4).flatten(3)
    pos_y = torch.stack((pos_y[:, :, :, 0::2].sin(), pos_y[:, :, :, 1::2].cos()), dim=4).flatten(3)
    return torch.cat((pos_y, pos_x), dim=3).permute(0, 3, 1, 2)


def get_sinusoid_encoding_table(n_position, d_hid):
    def angles(position):
        return [position / np.power(10000, 2 * (j // 2) / d_hid) for j in range(d_hid)]

    table = np.array([angles(p) for p in range(n_position)])
    table[:, 0::2] = np.sin(table[:, 0::2])
    table[:, 1::2] = np.cos(table[:, 1::2])
    return torch.FloatTensor(table).unsqueeze(0)


class PostNormLayer(nn.Module):
    """What DETR's encoder and decoder layers share: the feed-forward block and the first two
    post-norms with their dropouts, under DETR's state_dict names."""

    def add_feed_forward(self, d, ff, dropout):
        # After the attention modules, so the state_dict keeps DETR's order.
        self.linear1 = nn.Linear(d, ff)
        self.dropout = nn.Dropout(dropout)
        self.linear2 = nn.Linear(ff, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.dropout1 = nn.Dropout(dropout)
        self.dropout2 = nn.Dropout(dropout)

    def feed_forward(self, x):
        return self.linear2(self.dropout(F.relu(self.linear1(x))))


class EncoderLayer(PostNormLayer):
    def __init__(self, d, nhead, ff, dropout):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d, nhead, dropout=dropout)
        self.add_feed_forward(d, ff, dropout)

    def forward(self, src, pos, key_padding_mask=None):  # post-norm
        q = k = src + pos
        src2 = self.self_attn(q, k, value=src, key_padding_mask=key_padding_mask)[0]
        src = self.norm1(src + self.dropout1(src2))
        return self.norm2(src + self.dropout2(self.feed_forward(src)))


class DecoderLayer(PostNormLayer):
    def __init__(self, d, nhead, ff, dropout):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d, nhead, dropout=dropout)
        self.multihead_attn = nn.MultiheadAttention(d, nhead, dropout=dropout)
        self.add_feed_forward(d, ff, dropout)
        self.norm3 = nn.LayerNorm(d)
        self.dropout3 = nn.Dropout(dropout)

    def forward(self, tgt, memory, pos, query_pos):
        q = k = tgt + query_pos
        tgt = self.norm1(tgt + self.dropout1(self.self_attn(q, k, value=tgt)[0]))
        tgt2 = self.multihead_attn(query=tgt + query_pos, key=memory + pos, value=memory)[0]
        tgt = self.norm2(tgt + self.dropout2(tgt2))
        return self.norm3(tgt + self.dropout3(self.feed_forward(tgt)))


class Encoder(nn.Module):
    def __init__(self, n, d, nhead, ff, dropout):
        super().__init__()
        self.layers = nn.ModuleList([EncoderLayer(d, nhead, ff, dropout) for _ in range(n)])

    def forward(self, src, pos, key_padding_mask=None):
        for layer in self.layers:
            src = layer(src, pos, key_padding_mask)
        return src


class Decoder(nn.Module):
    def __init__(self, n, d, nhead, ff, dropout):
        super().__init__()
        self.layers = nn.ModuleList([DecoderLayer(d, nhead, ff, dropout) for _ in range(n)])
        self.norm = nn.LayerNorm(d)

    def forward(self, tgt, memory, pos, query_pos):
        for layer in self.layers:
            tgt = layer(tgt, memory, pos, query_pos)
        return self.norm(tgt)


class Transformer(nn.Module):
    def __init__(self, c):
        super().__init__()
        args = (c["d_model"], c["nheads"], c["dim_feedforward"], c["dropout"])
        self.encoder = Encoder(c["enc_layers"], *args)
        self.decoder = Decoder(c["dec_layers"], *args)

    def forward(self, src, pos, query_pos):
        memory = self.encoder(src, pos)
        hs = self.decoder(torch.zeros_like(query_pos), memory, pos, query_pos)
        return hs.transpose(0, 1)


class DETRVAE(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.c = c
        d, k = c["d_model"], c["chunk_size"]
        frozen = c["frozen_bn"]
        if c["cameras"]:
            self.backbone = ResNet18Body(3, frozen)
            self.input_proj = nn.Conv2d(512, d, kernel_size=1)
        if c["sa_sensors"] > 0:
            self.sa_backbone = ResNet18Body(c["sa_channels"], frozen)
            self.sa_input_proj = nn.Conv2d(512, d, kernel_size=1)
        self.input_proj_robot_state = nn.Linear(c["qpos_dim"] + c["qvel_dim"], d)
        if c["affordance_token"]:
            self.affordance_proj = nn.Linear(3, d)
        self.transformer = Transformer(c)
        self.query_embed = nn.Embedding(k, d)
        self.action_head = nn.Linear(d, c["action_dim"])
        self.is_pad_head = nn.Linear(d, 1)
        self.additional_pos_embed = nn.Embedding(3 if c["affordance_token"] else 2, d)
        self.latent_out_proj = nn.Linear(c["latent_dim"], d)
        if c["use_vae"]:
            args = (d, c["nheads"], c["dim_feedforward"], c["dropout"])
            self.encoder = Encoder(c["vae_enc_layers"], *args)
            self.cls_embed = nn.Embedding(1, d)
            self.encoder_action_proj = nn.Linear(c["action_dim"], d)
            self.encoder_joint_proj = nn.Linear(c["qpos_dim"], d)
            self.latent_proj = nn.Linear(d, 2 * c["latent_dim"])
            self.register_buffer("pos_table", get_sinusoid_encoding_table(k + 2, d))

    def tokens(self, images, body, proj):
        """ACT's per-image loop: each image through the backbone, maps joined along width."""
        feats, poss = [], []
        for i in range(images.shape[1]):
            f = proj(body(images[:, i]))
            feats.append(f)
            poss.append(position_embedding_sine(f, self.c["d_model"] // 2))
        src = torch.cat(feats, axis=3)
        pos = torch.cat(poss, axis=3)
        bs = src.shape[0]
        return src.flatten(2).permute(2, 0, 1), pos.flatten(2).permute(2, 0, 1).repeat(1, bs, 1)

    def forward(self, qpos, images=None, qvel=None, sa=None, affordance=None, actions=None,
                is_pad=None):
        c = self.c
        bs = qpos.shape[0]
        mu = logvar = None
        if c["use_vae"] and actions is not None:
            action_embed = self.encoder_action_proj(actions)
            qpos_embed = self.encoder_joint_proj(qpos).unsqueeze(1)
            cls_embed = self.cls_embed.weight.unsqueeze(0).repeat(bs, 1, 1)
            x = torch.cat([cls_embed, qpos_embed, action_embed], axis=1).permute(1, 0, 2)
            mask = torch.cat([torch.full((bs, 2), False), is_pad], axis=1)
            pos = self.pos_table.clone().detach().permute(1, 0, 2)
            out = self.encoder(x, pos, key_padding_mask=mask)[0]
            latent_info = self.latent_proj(out)
            mu = latent_info[:, :c["latent_dim"]]
            logvar = latent_info[:, c["latent_dim"]:]
            std = logvar.div(2).exp()
            latent = mu + std * torch.randn_like(std)
        else:
            latent = torch.zeros([bs, c["latent_dim"]], dtype=torch.float32)
        proprio = qpos if c["qvel_dim"] == 0 else torch.cat([qpos, qvel], 1)
        one_d = [self.latent_out_proj(latent), self.input_proj_robot_state(proprio)]
        if c["affordance_token"]:
            one_d.append(self.affordance_proj(affordance))
        src = [torch.stack(one_d, axis=0)]
        pos = [self.additional_pos_embed.weight.unsqueeze(1).repeat(1, bs, 1)]
        if c["cameras"]:
            s, p = self.tokens(images, self.backbone, self.input_proj)
            src.append(s)
            pos.append(p)
        if c["sa_sensors"] > 0:
            s, p = self.tokens(sa, self.sa_backbone, self.sa_input_proj)
            src.append(s)
            pos.append(p)
        query_pos = self.query_embed.weight.unsqueeze(1).repeat(1, bs, 1)
        hs = self.transformer(torch.cat(src, 0), torch.cat(pos, 0), query_pos)
        return self.action_head(hs), self.is_pad_head(hs), mu, logvar


class CwtCnn(nn.Module):
    """models/cwt_cnn.h: x [B, C, H, W] -> logits [B, num_classes]. Stages of 3x3 conv (no
    bias), batch norm, ReLU and a 2x2 ceil-mode max pool; global average, dropout, linear."""

    def __init__(self, in_channels, in_height, channels, stem_stride, num_classes=3,
                 dropout=0.0):
        super().__init__()
        layers, cin = [], in_channels
        for i, cout in enumerate(channels):
            layers += [nn.Conv2d(cin, cout, 3, stem_stride if i == 0 else 1, 1, bias=False),
                       nn.BatchNorm2d(cout), nn.ReLU(), nn.MaxPool2d(2, ceil_mode=True)]
            cin = cout
        self.features = nn.Sequential(*layers)
        self.head = nn.Sequential(nn.AdaptiveAvgPool2d((1, 1)), nn.Flatten(), nn.Dropout(dropout),
                                  nn.Linear(cin, num_classes))
        self.register_buffer("input_mean", torch.zeros(in_channels, in_height, 1))
        self.register_buffer("input_std", torch.ones(in_channels, in_height, 1))

    def forward(self, x):
        return self.head(self.features((x - self.input_mean) / self.input_std))


class SeqMlp(nn.Module):
    """models/seq_mlp.h: x [B, C, T] -> logits [B, num_classes], each channel standardised."""

    def __init__(self, in_channels, in_samples, hidden, num_classes=3, dropout=0.0):
        super().__init__()
        layers, width = [nn.Flatten()], in_channels * in_samples
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU(), nn.Dropout(dropout)]
            width = h
        layers.append(nn.Linear(width, num_classes))
        self.layers = nn.Sequential(*layers)
        self.register_buffer("input_mean", torch.zeros(in_channels, 1))
        self.register_buffer("input_std", torch.ones(in_channels, 1))

    def forward(self, x):
        return self.layers((x - self.input_mean) / self.input_std)
