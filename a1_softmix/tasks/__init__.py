"""The paper's tasks: reward terms, commands, terminations (configured in conf/task/)."""
