"""The optional paraphrase backend against a local OpenAI-compatible test server."""

from __future__ import annotations

import json
import logging
import threading
from http.server import BaseHTTPRequestHandler, HTTPServer

import pytest

from pipeline.params.data import ParaphraseParams
from pipeline.qa.paraphrase import paraphrase_records


@pytest.fixture
def server():
    replies: list = []
    seen_auth: list = []

    class Handler(BaseHTTPRequestHandler):
        def do_POST(self):  # noqa: N802
            body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
            assert body["messages"][0]["role"] == "user"
            seen_auth.append(self.headers.get("Authorization"))
            reply = replies.pop(0)
            if reply is None:
                self.send_response(500)
                self.end_headers()
                return
            data = reply.encode() if isinstance(reply, str) else json.dumps(
                {"choices": [{"message": {"content": reply[0]}}]}).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args):
            pass

    httpd = HTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield httpd, replies, seen_auth
    httpd.shutdown()


def record(question="What does CV01S_Operation1_1 act on?", anchor="CV01S_Operation1_1"):
    return {"input": question, "output": "Valve_Body", "anchor_text": anchor}


def test_good_malformed_and_failed_replies(server, monkeypatch, caplog):
    httpd, replies, seen_auth = server
    monkeypatch.setenv("TEST_PARAPHRASE_KEY", "s3cret")
    params = ParaphraseParams(enabled=True, base_url=f"http://127.0.0.1:{httpd.server_port}/v1", model="m",
                              api_key_env="TEST_PARAPHRASE_KEY", timeout_s=5.0)
    replies += [("Which object is worked on in CV01S_Operation1_1?",),   # good
                ("Which object is worked on in that operation?",),     # lost the anchor
                ("line one?\nline two?",),                             # not one line
                "not json",                                            # malformed body
                None]                                                  # HTTP 500
    with caplog.at_level(logging.INFO):
        out = paraphrase_records([record() for _ in range(5)], params, logging.getLogger("test"))
    assert out[0]["input"] == "Which object is worked on in CV01S_Operation1_1?" and out[0]["paraphrased"]
    assert all(r["input"] == record()["input"] and "paraphrased" not in r for r in out[1:])
    assert all(r["output"] == "Valve_Body" for r in out)
    assert seen_auth[0] == "Bearer s3cret"
    assert "1 accepted, 2 rejected, 2 failed" in caplog.text
    assert "s3cret" not in caplog.text


def test_unreachable_endpoint_keeps_templates():
    params = ParaphraseParams(enabled=True, base_url="http://127.0.0.1:9/v1", model="m", api_key_env="NO_SUCH_ENV",
                              timeout_s=1.0)
    out = paraphrase_records([record()], params, logging.getLogger("test"))
    assert out == [record()]
