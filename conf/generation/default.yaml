# Language generation (section IV): bigram LM search checked by LSP.
mode: relational        # relational: noun-relation-noun, as Table III | best: the most probable description LSP resolves to the target alone
depth: 1                # relation nesting: 2 describes the landmark relationally too
max_adjectives: 2       # adjectives before a noun
phrases_per_segment: 4  # noun phrases kept per segment for combination
target_articles: ["", "the", "a"]
landmark_articles: ["the", "a"]
max_checks: 60          # LSP runs on full descriptions per target, in LM order
max_phrase_checks: 20   # LSP runs on noun phrases per segment
lm_interpolation: 0.8   # weight of the bigram relative frequency against the add-one unigram
min_count: 2            # words and relation phrases seen fewer times in training are not generated
min_relation_count: 5   # relation phrases seen fewer times are not generated
prefilter: true         # try a phrase on a segment only where its words' classifiers fire (false: LSP on every phrase)
lsp_weight: 30.0        # tuned on GRE3D3's Table III folds (seed 0); task=generation re-chooses it per fold on training scenes (conf/task/generation.yaml tune).
                        # ranking: log p(z) + lsp_weight * (Σ log σ(word scores on their objects) + relation_weight * relation contrast); 0: LM only, as the paper
relation_weight: 1.0    # as lsp_weight (tuned on GRE3D3's reported folds; re-chosen per fold by task.tune).
                        # the relation predicate's score on (target, landmark) minus its mean over the scene's other pairs, next to the words' (1: the same footing)
solver: highs           # inference during the search (lp, highs, milp): HiGHS needs no compilation per new problem shape
