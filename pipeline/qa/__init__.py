"""Question/answer synthesis from knowledge graphs: facts, mentions, templates, datasets."""
