"""The graph QA model: graph tokens -> dual projectors -> frozen backbone -> answer decoder.

For one question over graph G with chosen token names n_1..n_m (entities, then their
relations' rows, laid out by :mod:`pipeline.alignment.context`):

    structural rows S [m, d_s]:
        anchored  CompGCN over G with inputs [semantic(e), structure(e), anchor(e)]
                  (trained here): e's type and process position
                  (:func:`pipeline.alignment.data.structure_features`), whether the
                  question mentions e and by which relations e touches a mentioned
                  entity (:func:`pipeline.alignment.data.anchor_features`)
        paper     the self-supervised CompGCN's embeddings (graph_encoder stage, frozen)
    semantic rows   T [m, d_t]: the text encoder's name vectors
    E_G = concat(act(MLP_s(S)), act(MLP_t(T)))                        [m, H]
    h = Backbone([prefix] <kg_start> E_G <kg_end> text [suffix])      [L, H]  (frozen)

and the decoder reads h:

    pointer   keys = h + E_G at the graph-token positions, query = mean of h over the
              text; picks entity tokens one at a time until stop (:class:`PointerDecoder`)
    program   the same keys and query choose a fact category and its anchor entity, and
              the graph answers with that fact, whole and in its order (:class:`ProgramDecoder`)
    generate  a causal backbone continues the prompt with the answer's tokens
              (:mod:`pipeline.alignment.generation`)

Only the GCN (anchored), the projectors, ``<kg_start>``/``<kg_end>`` and the decoder head
(pointer or program) are trained; :meth:`trainable_state` is what a checkpoint stores.

Ablations (``ModelConfig.ablation``, the paper's Table 3):

    no_gcn        S = 0: the semantic rows alone carry the graph (no GCN is built)
    no_relation   the relation tokens leave the context (:class:`~pipeline.alignment.data.QAInputs`)
    no_entity     the entity tokens leave the context; the pointer still ranks the same
                  candidates, by their E_G rows alone (keys without the backbone's view)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import Tensor, nn
from torch.nn.utils.rnn import pad_sequence

from pipeline.alignment.backbone import Backbone
from pipeline.alignment.choices import ABLATIONS, DECODERS, MODES  # noqa: F401  (re-exported)
from pipeline.alignment.context import PromptLayout
from pipeline.alignment.pointer import PointerDecoder
from pipeline.alignment.program import ProgramDecoder
from pipeline.alignment.projectors import GraphTokenProjector
from pipeline.encoders.compgcn import CompGCNEncoder
from pipeline.encoders.link_prediction import NUM_RELATIONS
from pipeline.errors import ConfigError
from pipeline.graphs.schema import ENTITY_TYPES

ANCHOR_FEATURES = 2 * NUM_RELATIONS + 1     # see pipeline.alignment.data.anchor_features
ORDER_FREQUENCIES = 8                        # sinusoid frequencies of a process position
STRUCTURE_FEATURES = len(ENTITY_TYPES) + 1 + 2 * ORDER_FREQUENCIES   # see data.structure_features


@dataclass
class ModelConfig:
    """The model's shape, built from validated ``align`` params
    (:func:`pipeline.alignment.checkpoint.model_config`) or read back from a checkpoint
    beside them; its choices are not checked again here."""

    mode: str                         # one of MODES
    decoder: str                      # one of DECODERS
    semantic_dim: int                 # text-encoder vector size
    structural_dim: int               # paper: the graph encoder's embed_dim; anchored: gcn embed_dim
    projector_activation: str         # one of ACTIVATIONS
    gcn: dict                         # CompGCNEncoder kwargs (anchored; empty in paper mode)
    max_answer_entities: int
    ablation: str                     # one of ABLATIONS

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class Batch:
    """Collated questions (see :func:`pipeline.alignment.data.collate`).

    ``token_rows`` index the rows of the structural table: for ``anchored`` the GCN's
    output (nodes of ``graph``, then ``NUM_RELATIONS`` forward relation rows); for
    ``paper`` the rows of ``structural``.
    """

    text_ids: list[Tensor]            # B x [n_i] task + question ids
    token_counts: list[int]           # B x m_i graph tokens
    semantic: Tensor                  # [sum m_i, d_t]
    token_rows: Tensor                # [sum m_i]
    entity_mask: Tensor               # [B, M] True where a token is an entity (pointer choices)
    in_context: Tensor | None = None  # [sum m_i] False: the token is a pointer candidate only (no_entity)
    node_features: Tensor | None = None   # anchored: [N, d_t + STRUCTURE_FEATURES + ANCHOR_FEATURES]
    edge_index: Tensor | None = None      # anchored: [2, E]
    edge_type: Tensor | None = None       # anchored: [E]
    structural: Tensor | None = None      # paper: [S, d_s]
    pointer_targets: Tensor | None = None  # [B, T] (pointer.target_sequences)
    program_targets: Tensor | None = None  # [B, 2] category, anchor token (program.program_targets)
    answer_ids: list[Tensor] | None = None  # generate: B x [a_i] answer ids ending with EOS

    def to(self, device: torch.device) -> "Batch":
        move = lambda t: t.to(device) if isinstance(t, Tensor) else t  # noqa: E731
        return Batch(**{k: ([move(x) for x in v] if isinstance(v, list) and v and isinstance(v[0], Tensor)
                            else move(v)) for k, v in vars(self).items()})


@dataclass
class Encoded:
    inputs: Tensor              # [B, L, H] the backbone's input embeddings (soft and word tokens)
    hidden: Tensor              # [B, L, H] its last hidden states
    logits: Tensor | None       # [B, L, V] next-token logits (causal backbones)
    prompt_end: list[int]       # index of each question's last prompt position
    graph: list[Tensor]         # B x [m_i, H] each question's E_G (all its graph tokens, in context or not)


class GraphQAModel(nn.Module):
    def __init__(self, config: ModelConfig, backbone: Backbone):
        super().__init__()
        if config.decoder == "generate" and backbone.kind != "causal":
            raise ConfigError("align.decoder 'generate' needs a causal backbone (align.backbone.kind: causal)")
        self.config, self.backbone = config, backbone
        hidden = backbone.hidden_size
        # the anchored GCN always has the skip path (align has no knob for it)
        self.gcn = (CompGCNEncoder(config.semantic_dim + STRUCTURE_FEATURES + ANCHOR_FEATURES, NUM_RELATIONS,
                                   skip=True, **config.gcn)
                    if config.mode == "anchored" and config.ablation != "no_gcn" else None)
        self.projector = GraphTokenProjector(config.structural_dim, config.semantic_dim, hidden,
                                             config.projector_activation)
        scale = backbone.model.get_input_embeddings().weight.std().item()   # the backbone's embedding scale
        self.kg_start = nn.Parameter(torch.randn(hidden) * scale)
        self.kg_end = nn.Parameter(torch.randn(hidden) * scale)
        self.pointer = PointerDecoder(hidden, config.max_answer_entities) if config.decoder == "pointer" else None
        self.program = ProgramDecoder(hidden) if config.decoder == "program" else None
        self.layout = PromptLayout.for_tokenizer(backbone.tokenizer, backbone.kind == "causal")

    # ---- parameters ------------------------------------------------------------------
    def trainable_state(self) -> dict[str, Tensor]:
        """Every parameter outside the frozen backbone (what a checkpoint stores)."""
        return {k: v for k, v in self.state_dict().items() if not k.startswith("backbone.")}

    @property
    def device(self) -> torch.device:
        return self.kg_start.device

    # ---- forward ---------------------------------------------------------------------
    def graph_token_embeddings(self, batch: Batch) -> Tensor:
        """E_G of every question, concatenated: [sum m_i, H]."""
        if self.config.ablation == "no_gcn":
            rows = batch.semantic.new_zeros(batch.semantic.shape[0], self.config.structural_dim)
        else:
            if self.gcn is not None:
                ent, rel = self.gcn(batch.node_features, batch.edge_index, batch.edge_type)   # [N, d], [2R, d]
                table = torch.cat([ent, rel[:NUM_RELATIONS]])
            else:
                table = batch.structural
            rows = table[batch.token_rows]
        return self.projector(rows, batch.semantic)

    def context_masks(self, batch: Batch) -> list[Tensor]:
        """Per question, which of its graph tokens the backbone reads: B x [m_i] bool."""
        if batch.in_context is None:
            return [torch.ones(m, dtype=torch.bool, device=self.device) for m in batch.token_counts]
        return list(batch.in_context.to(self.device).split(batch.token_counts))

    def prompt_sequences(self, batch: Batch, with_answers: bool = False,
                         graph: list[Tensor] | None = None) -> tuple[list[Tensor], list[int]]:
        """Each question's input embeddings [L_i, H] and the index of its last prompt position
        (the answer's tokens follow it when ``with_answers``). The k-th graph token in the
        context sits at position ``len(prefix) + 1 + k``. ``graph``: the questions' E_G
        (B x [m_i, H]) when already computed."""
        graph = graph if graph is not None else list(self.graph_token_embeddings(batch).split(batch.token_counts))
        embed = self.backbone.embed
        device = self.device
        prefix = torch.tensor(self.layout.prefix, dtype=torch.long, device=device)
        suffix = torch.tensor(self.layout.suffix, dtype=torch.long, device=device)
        sequences, prompt_end = [], []
        for b, (tokens, keep) in enumerate(zip(graph, self.context_masks(batch))):
            text = torch.cat([batch.text_ids[b].to(device), suffix])
            parts = [embed(prefix[None])[0], self.kg_start[None], tokens[keep], self.kg_end[None],
                     embed(text[None])[0]]
            prompt_end.append(sum(p.shape[0] for p in parts) - 1)
            if with_answers:
                parts.append(embed(batch.answer_ids[b][None].to(device))[0])
            sequences.append(torch.cat(parts))
        return sequences, prompt_end

    def encode(self, batch: Batch, with_answers: bool = False) -> Encoded:
        """Run the backbone on the padded prompts."""
        graph = list(self.graph_token_embeddings(batch).split(batch.token_counts))
        sequences, prompt_end = self.prompt_sequences(batch, with_answers, graph)
        lengths = torch.tensor([s.shape[0] for s in sequences], device=self.device)
        inputs = pad_sequence(sequences, batch_first=True)                              # [B, L, H]
        mask = (torch.arange(inputs.shape[1], device=self.device)[None] < lengths[:, None]).long()
        out = self.backbone(inputs, mask)
        return Encoded(inputs, out.hidden, out.logits, prompt_end, graph)

    def pointer_inputs(self, batch: Batch, encoded: Encoded) -> tuple[Tensor, Tensor, Tensor]:
        """(keys [B, M, H], mask [B, M], query [B, H]) of the pointer decoder.

        A key is a graph token's E_G plus, when the token is in the context, the backbone's
        output at it (a residual path: what the graph encoder says of an entity reaches the
        pointer directly, what the backbone read in the question is added to it). The query
        is the mean of the backbone's outputs over the text (task and question) positions.
        """
        start = len(self.layout.prefix) + 1
        keys, text = [], torch.zeros(encoded.hidden.shape[:2], device=encoded.hidden.device)   # text: [B, L]
        for b, (graph, keep, ids) in enumerate(zip(encoded.graph, self.context_masks(batch), batch.text_ids)):
            m = int(keep.sum())
            seen = torch.zeros_like(graph)                                               # [m_i, H]
            seen[keep] = encoded.hidden[b, start:start + m]
            keys.append(graph + seen)
            text[b, start + m + 1:start + m + 1 + len(ids)] = 1.0 / len(ids)
        keys = pad_sequence(keys, batch_first=True)                                     # [B, M, H]
        query = torch.einsum("bl,blh->bh", text, encoded.hidden)
        return keys, batch.entity_mask, query

    def forward(self, batch: Batch) -> tuple[Tensor, Tensor]:
        """Training logits and targets for :func:`~pipeline.alignment.loss.alignment_loss`.

        pointer: logits [B, T, M + 1], targets [B, T]; program: logits [B, 2, W], targets
        [B, 2]; generate: logits [B, A, V] of the answer positions, targets [B, A] (padding ``-100``).
        """
        with_answers = self.config.decoder == "generate"
        encoded = self.encode(batch, with_answers=with_answers)
        if self.pointer is not None:
            keys, mask, query = self.pointer_inputs(batch, encoded)
            return self.pointer(keys, mask, query, batch.pointer_targets), batch.pointer_targets
        if self.program is not None:
            return self.program(*self.pointer_inputs(batch, encoded)), batch.program_targets
        rows, targets = [], []
        logits = encoded.logits
        for b, answer in enumerate(batch.answer_ids):
            start = encoded.prompt_end[b]          # position predicting the first answer token
            rows.append(logits[b, start:start + len(answer)])
            targets.append(answer.to(logits.device))
        return (pad_sequence(rows, batch_first=True),
                pad_sequence(targets, batch_first=True, padding_value=-100))
