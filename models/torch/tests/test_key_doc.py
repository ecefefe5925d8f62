import os
import re
import unittest

import _paths
from list_keys import generated_sections

DOC = os.path.join(_paths.REPO_DIR, "docs", "checkpoint-keys.md")


class KeyDocument(unittest.TestCase):
    def test_generated_sections_of_the_key_document_match_the_twin(self):
        if not os.path.exists(DOC):
            self.skipTest(f"{DOC} not found")
        with open(DOC) as f:
            text = f.read()
        for name, body in generated_sections().items():
            m = re.search(rf"<!-- generated:{re.escape(name)} -->\n(.*?)<!-- end generated -->", text, re.S)
            self.assertIsNotNone(m, f"section {name} missing")
            self.assertEqual(m.group(1), body.rstrip("\n") + "\n",
                             f"section {name} is stale: run models/torch/list_keys.py --update-doc {DOC}")


if __name__ == "__main__":
    unittest.main()
