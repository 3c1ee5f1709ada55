# Names people use that WordNet 3.0 does not give the type: every entry is `name: what WordNet lacks`.
# Loaded by robogpt_replan.lexicon.load_colloquial into the type's aliases. Only a word that appears
# nowhere in wordnet.yaml may be here (tests/replan/test_lexicon.py checks it); a word WordNet files
# under the type but that the general rules leave out ("loo", a kind of the toilet room) stays out.
StoveBurner:
  cooktop: WordNet 3.0 has no cooktop, nor stovetop
TissueBox:
  kleenex: WordNet's Kleenex is a sister of facial tissue under tissue paper, not a name of it
SaltShaker:
  salt cellar: WordNet's saltcellar is a salt dish, a container beside the saltshaker; the British salt cellar is the shaker
Spatula:
  fish slice: WordNet's fish slice is a sister of the spatula under food turner, not a name of it
ToiletPaper:
  loo roll: WordNet 3.0 has no loo roll, and files toilet paper as a substance, so the type has no sense
