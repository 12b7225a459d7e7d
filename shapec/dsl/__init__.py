"""The organism DSL front end: grammar, parser, AST with spans, checks, expansion, formatter."""
