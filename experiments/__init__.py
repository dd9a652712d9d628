"""tilemover: experiments."""
