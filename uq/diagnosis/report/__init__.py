"""What a diagnosis returns: the result records, the competing explanations and the words."""
