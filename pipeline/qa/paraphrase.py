"""Optional LLM paraphrasing of training questions through an OpenAI-compatible endpoint.

Off by default and never needed: the template path stands alone. When enabled
(``qa.paraphrase.enabled``), each training question is sent to ``{base_url}/chat/completions``
with the prompt below; the API key is read from the environment variable named by
``api_key_env`` and never logged. A reply is accepted only if it is one line of at most
300 characters, ends in "?", "." or ":" and still contains the anchor's mention verbatim
(so the question stays about the same entity and stays answerable); otherwise, and on any
HTTP or timeout error, the template question is kept. Accepted and rejected counts are
logged. Records that were paraphrased carry ``"paraphrased": true``.
"""

from __future__ import annotations

import http.client
import json
import logging
import os
import urllib.request
from typing import Any

from pipeline.params.data import ParaphraseParams

PROMPT = ("Rewrite the following question about an assembly process in different words. Keep every "
          "identifier and every quoted or named part, tool, step and operation exactly as written, "
          "keep the meaning, and reply with the rewritten question only.\n\nQuestion: {question}")


def request_paraphrase(question: str, params: ParaphraseParams) -> str:
    """One chat completion; raises ``OSError``/``ValueError`` on transport or format errors."""
    body = json.dumps({"model": params.model, "temperature": 0.7,
                       "messages": [{"role": "user", "content": PROMPT.format(question=question)}]}).encode()
    headers = {"Content-Type": "application/json"}
    key = os.environ.get(params.api_key_env)
    if key:
        headers["Authorization"] = f"Bearer {key}"
    req = urllib.request.Request(params.base_url.rstrip("/") + "/chat/completions", body, headers)
    with urllib.request.urlopen(req, timeout=params.timeout_s) as resp:
        reply = json.loads(resp.read().decode("utf-8"))
    try:
        return str(reply["choices"][0]["message"]["content"]).strip()
    except (KeyError, IndexError, TypeError) as e:
        raise ValueError(f"unexpected reply shape: {e}") from None


def acceptable(paraphrase: str, record: dict[str, Any]) -> bool:
    return (0 < len(paraphrase) <= 300 and "\n" not in paraphrase and paraphrase[-1] in "?.:"
            and record["anchor_text"] in paraphrase and paraphrase != record["input"])


def paraphrase_records(records: list[dict[str, Any]], params: ParaphraseParams,
                       logger: logging.Logger | logging.LoggerAdapter) -> list[dict[str, Any]]:
    out, accepted, rejected, failed = [], 0, 0, 0
    for record in records:
        try:
            text = request_paraphrase(record["input"], params)
        except (OSError, ValueError, http.client.HTTPException):  # URLError is an OSError
            failed += 1
            out.append(record)
            continue
        if acceptable(text, record):
            accepted += 1
            out.append({**record, "input": text, "paraphrased": True})
        else:
            rejected += 1
            out.append(record)
    logger.info("paraphrase: %d accepted, %d rejected, %d failed requests", accepted, rejected, failed)
    return out
