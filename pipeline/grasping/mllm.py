"""The ``mllm`` planner: ask an OpenAI-compatible vision chat endpoint what to grasp next.

The model sees the vision-enhanced image (every perceived object labelled with its name,
an arrow to it; :func:`pipeline.vision.enhance.enhance`) and :data:`PROMPT`, and must reply
with exactly one JSON object ``{"next": "<label>"}`` naming one of the listed labels.

The reply is untrusted text. :func:`parse_reply` accepts only that object (optionally in
one fenced code block): anything else, such as prose, extra keys, an instruction embedded
in the text, a label that is not in the scene, an HTTP error or an oversized body, is a
:class:`ReplyError`, and the planner falls back to ``geometric`` for that decision and
records why. Nothing in a reply is ever executed or passed on, only matched against the
label list. The API key is read from the environment variable the params name and is
never logged.
"""

from __future__ import annotations

import base64
import json
import os
import re

import cv2
import numpy as np

from pipeline.errors import AssemMateError
from pipeline.grasping.planners import Choice, GeometricPlanner, PlanningState
from pipeline.params.grasp import MllmParams
from pipeline.vision.enhance import enhance

PROMPT = """You see a tray of parts and tools from above. Every object is labelled with its name \
and an arrow pointing at it.
Goal: pick up the {target}. A robot can only pick an object that nothing lies on; objects lying on \
the target, directly or on top of others, must be removed first, the topmost first.
Which object should the robot pick next? Choose exactly one of these labels:
{labels}
Reply with only a JSON object and nothing else: {{"next": "<label>"}}"""

_FENCE = re.compile(r"^```(?:json)?\s*(\{.*\})\s*```$", re.DOTALL)


class ReplyError(AssemMateError):
    """A reply of the vision chat model that cannot be used (the reason is the message)."""


def build_prompt(target: str, labels: list[str]) -> str:
    return PROMPT.format(target=target, labels="\n".join(f"- {label}" for label in labels))


def parse_reply(text: str, labels: list[str]) -> str:
    """The label a reply names; :class:`ReplyError` unless the reply is exactly
    ``{"next": "<one of labels>"}`` (whitespace and one ```json fence allowed)."""
    body = text.strip()
    fenced = _FENCE.match(body)
    if fenced:
        body = fenced.group(1)
    try:
        reply = json.loads(body)
    except ValueError:
        raise ReplyError("not a JSON object") from None
    if not isinstance(reply, dict) or set(reply) != {"next"} or not isinstance(reply["next"], str):
        raise ReplyError('not exactly {"next": "<label>"}')
    if reply["next"] not in labels:
        raise ReplyError("names no object in the scene")
    return reply["next"]


class ChatClient:
    """POST ``{endpoint}/chat/completions`` with one text + image user message."""

    def __init__(self, params: MllmParams):
        self.params = params

    def ask(self, prompt: str, image_png: bytes) -> str:
        import requests

        headers = {"Content-Type": "application/json"}
        key = os.environ.get(self.params.api_key_env)
        if key:
            headers["Authorization"] = f"Bearer {key}"
        image = "data:image/png;base64," + base64.b64encode(image_png).decode("ascii")
        body = {"model": self.params.model, "temperature": 0, "max_tokens": 64,
                "messages": [{"role": "user", "content": [{"type": "text", "text": prompt},
                                                          {"type": "image_url", "image_url": {"url": image}}]}]}
        url = self.params.endpoint.rstrip("/") + "/chat/completions"
        try:
            with requests.post(url, json=body, headers=headers, timeout=self.params.timeout_s, stream=True) as r:
                raw = r.raw.read(self.params.max_reply_bytes + 1, decode_content=True)
                status = r.status_code
        except requests.RequestException as e:
            raise ReplyError(f"request failed ({type(e).__name__})") from None
        if status != 200:
            raise ReplyError(f"HTTP {status}")
        if len(raw) > self.params.max_reply_bytes:
            raise ReplyError(f"reply longer than {self.params.max_reply_bytes} bytes")
        try:
            content = json.loads(raw)["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError):
            raise ReplyError("not an OpenAI chat completion") from None
        if not isinstance(content, str):
            raise ReplyError("message content is not text")
        return content


class MllmPlanner:
    name = "mllm"

    def __init__(self, params: MllmParams, fallback: GeometricPlanner, client: ChatClient | None = None):
        self.client = client or ChatClient(params)
        self.fallback = fallback

    def image(self, state: PlanningState) -> np.ndarray:
        """The vision-enhanced BGR image the model is shown."""
        bgr = np.ascontiguousarray(state.observation.rgb[..., ::-1])
        enhanced, _, _ = enhance(bgr, [p.mask for p in state.percepts], [p.label for p in state.percepts])
        return enhanced

    def choose(self, state: PlanningState) -> Choice:
        if not state.percepts:
            return Choice(None, self.name)
        labels = [p.label for p in state.percepts]
        ok, png = cv2.imencode(".png", self.image(state))
        reply = ""
        try:
            reply = self.client.ask(build_prompt(state.target, labels), png.tobytes())
            label = parse_reply(reply, labels)
        except ReplyError as e:
            geometric = self.fallback.choose(state)
            return Choice(geometric.index, self.name, fallback=str(e), reply=reply[:200])
        return Choice(labels.index(label), self.name, reply=reply[:200])
