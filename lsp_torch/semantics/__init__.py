"""The language side: lambda terms, CCG parsing, lexicon induction, evaluation graphs. Knows no pixels."""
