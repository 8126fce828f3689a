"""Fine-tuning the planner model: chat datasets from synthetic scenes, OpenAI supervised jobs, and
a LoRA adapter for the embedded SmolLM2 trained offline on the CPU.

- :mod:`covillm.finetune.dataset`: examples ``{"messages": [system, user, assistant]}`` built with
  the planner's own prompt, gold replies from the scene's ground truth, and their validator;
- :mod:`covillm.finetune.openai_jobs`: upload + supervised job requests (pure kwargs builders)
  and a job follower;
- :mod:`covillm.finetune.lora`: LoRA training of SmolLM2-135M-Instruct from its GGUF (peft);
- :mod:`covillm.finetune.ft_backend`: the tuned model as an
  :class:`~covillm.planning.llm.base.LLMBackend` (planner ``local-ft``).
"""

from covillm.errors import CovillmError


class FinetuneError(CovillmError):
    """A fine-tuning input or run is unusable (bad dataset, missing key, missing package)."""


__all__ = ["FinetuneError"]
