"""What a person reads: figures, the terminal summary, the demo."""
