"""The interactive system of section VI: a web page to point, describe, learn online and ask for descriptions."""
