//! Champion controllers emitted by `servogp export`. Generated code only: never edit by hand.
