"""The alignment tests' tiny backbones and QA set, shared with the baselines' tests."""

from tests.alignment.conftest import tiny_bert_dir, tiny_chat_llama_dir, tiny_llama_dir, tiny_qa  # noqa: F401
