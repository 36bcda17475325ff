batch_size: 4
sequence: {length: 3}
embedding: 64
loss: {top_k: 0.5}
optimiser: {steps: 10}
