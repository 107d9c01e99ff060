"""Text-knowledge baselines (issue: comparison): the same questions with the graph's triples
or the product's assembly document as text in the prompt, retrieved under a token budget."""
