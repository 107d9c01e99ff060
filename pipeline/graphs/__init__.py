"""Knowledge graphs of assembly processes: schema, document parser, subgraphs, random graphs."""
