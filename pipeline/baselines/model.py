"""The text-knowledge baselines' model: the same frozen backbone reading knowledge as text.

For one question with prompt ids x (``[prefix] Knowledge/Document ... # Task ... # Question
q [suffix]``, :mod:`pipeline.baselines.prompts`; the zero-shot row's instruct model reads it
as a user turn, :meth:`~pipeline.alignment.context.PromptLayout.chat_turn`) and the entities
its knowledge mentions:

    h = Backbone(embed(x))                                            [L, H]  (frozen, or + LoRA)
    pointer   key(e) = mean over e's mention tokens of (h + embed(x)),
              query  = mean of h over the task and question tokens;
              the same :class:`~pipeline.alignment.pointer.PointerDecoder` as our model
    generate  a causal backbone continues the prompt with the answer's tokens

So the baselines differ from our model only in how the knowledge reaches the backbone:
as words instead of projected graph tokens. What is trained:

    pointer             the pointer decoder (and, +LoRA, the adapters)
    generate, frozen    nothing (in-context answering, as the paper's Text Triple row)
    generate, +LoRA     the adapters
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import Tensor, nn
from torch.nn.utils.rnn import pad_sequence

from pipeline.alignment.backbone import Backbone
from pipeline.alignment.context import PromptLayout
from pipeline.alignment.pointer import PointerDecoder
from pipeline.baselines.choices import METHODS  # noqa: F401  (re-exported)
from pipeline.errors import ConfigError
from pipeline.params.align import AlignParams, ComparisonParams


@dataclass
class TextModelConfig:
    method: str                       # one of METHODS
    decoder: str                      # pointer | generate
    max_answer_entities: int
    lora_r: int
    lora_alpha: int
    lora_targets: tuple[str, ...]
    chat: bool = False                # a causal backbone reads the prompt as a chat turn (the zero-shot row)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"baseline method must be one of {METHODS}, got {self.method!r}")

    @classmethod
    def from_params(cls, method: str, align: AlignParams, comparison: ComparisonParams,
                    chat: bool = False) -> TextModelConfig:
        """A baseline on align's decoder and answer length with the comparison's LoRA settings.

        Under align's program decoder the baselines keep the pointer (no program decoder is
        built over a text prompt's candidates): their rows are the paper's text baselines."""
        lora = comparison.lora
        decoder = "pointer" if align.decoder == "program" else align.decoder
        return cls(method, decoder, align.max_answer_entities, lora.r, lora.alpha, tuple(lora.target_modules), chat)

    @property
    def source(self) -> str:
        """text_triple | document: what the prompt's knowledge is."""
        return self.method.removesuffix("_lora")

    @property
    def lora(self) -> bool:
        return self.method.endswith("_lora")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class TextBatch:
    """Collated prompts (see :meth:`pipeline.baselines.data.TextInputs.collate`)."""

    input_ids: Tensor                 # [B, L] prompt ids (then answer ids for generate), padded
    attention_mask: Tensor            # [B, L]
    mention_weights: Tensor           # [B, M, L] row m: 1/k on each of candidate m's k mention tokens
    query_weights: Tensor             # [B, L] 1/n on each of the n task + question tokens
    entity_mask: Tensor               # [B, M] True for real candidates
    prompt_end: list[int]             # index of each prompt's last position
    pointer_targets: Tensor | None = None   # [B, T]
    answer_ids: list[Tensor] | None = None  # generate: B x [a_i]

    def to(self, device: torch.device) -> "TextBatch":
        move = lambda t: t.to(device) if isinstance(t, Tensor) else t  # noqa: E731
        return TextBatch(**{k: ([move(x) for x in v] if isinstance(v, list) and v and isinstance(v[0], Tensor)
                                else move(v)) for k, v in vars(self).items()})


def add_lora(backbone: Backbone, r: int, alpha: int, targets: tuple[str, ...]) -> None:
    """Wrap the backbone's model with peft LoRA adapters (the only backbone weights trained)."""
    from peft import LoraConfig, get_peft_model

    config = LoraConfig(r=r, lora_alpha=alpha, lora_dropout=0.0, target_modules=list(targets))
    try:
        backbone.model = get_peft_model(backbone.model, config)
    except ValueError as e:          # e.g. target modules the backbone does not have
        raise ConfigError(f"comparison.lora: {e}") from None


class TextQAModel(nn.Module):
    def __init__(self, config: TextModelConfig, backbone: Backbone):
        super().__init__()
        if config.decoder == "generate" and backbone.kind != "causal":
            raise ConfigError("decoder 'generate' needs a causal backbone (align.backbone.kind: causal)")
        self.config, self.backbone = config, backbone
        if config.lora:
            add_lora(backbone, config.lora_r, config.lora_alpha, config.lora_targets)
        self.pointer = (PointerDecoder(backbone.hidden_size, config.max_answer_entities)
                        if config.decoder == "pointer" else None)
        if config.chat and backbone.kind != "causal":
            raise ConfigError("a chat-turn prompt needs a causal backbone (align.backbone.kind: causal)")
        if config.chat and not getattr(backbone.tokenizer, "chat_template", None):
            raise ConfigError("the backbone's tokenizer has no chat template for the chat-turn prompt "
                              "(comparison.zero_shot.backbone: an instruct model)")
        # the chat turn is the zero-shot row's (an instruct model prompted as one); every trained
        # baseline keeps the bare layout our model reads, so the in-context lengths compare
        self.layout = (PromptLayout.chat_turn(backbone.tokenizer) if config.chat
                       else PromptLayout.for_tokenizer(backbone.tokenizer, backbone.kind == "causal"))

    @property
    def device(self) -> torch.device:
        return self.backbone.device

    def trainable_count(self) -> int:
        return sum(p.numel() for p in self.parameters() if p.requires_grad)

    def encode(self, batch: TextBatch) -> tuple[Tensor, Tensor, Tensor | None]:
        """(inputs [B, L, H], hidden [B, L, H], logits [B, L, V] | None)."""
        inputs = self.backbone.embed(batch.input_ids)
        out = self.backbone(inputs, batch.attention_mask)
        return inputs, out.hidden, out.logits

    def pointer_inputs(self, batch: TextBatch, inputs: Tensor, hidden: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        keys = torch.einsum("bml,blh->bmh", batch.mention_weights, hidden + inputs)      # [B, M, H]
        query = torch.einsum("bl,blh->bh", batch.query_weights, hidden)                  # [B, H]
        return keys, batch.entity_mask, query

    def forward(self, batch: TextBatch) -> tuple[Tensor, Tensor]:
        """Training logits and targets, as :meth:`pipeline.alignment.model.GraphQAModel.forward`."""
        inputs, hidden, logits = self.encode(batch)
        if self.pointer is not None:
            keys, mask, query = self.pointer_inputs(batch, inputs, hidden)
            return self.pointer(keys, mask, query, batch.pointer_targets), batch.pointer_targets
        rows, targets = [], []
        for b, answer in enumerate(batch.answer_ids):
            start = batch.prompt_end[b]
            rows.append(logits[b, start:start + len(answer)])
            targets.append(answer.to(logits.device))
        return (pad_sequence(rows, batch_first=True),
                pad_sequence(targets, batch_first=True, padding_value=-100))
