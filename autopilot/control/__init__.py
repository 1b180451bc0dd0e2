"""The control cascade: height and position -> attitude (quaternion error) -> body rates."""
