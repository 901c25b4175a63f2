import sys; sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__))); import ana
a=ana.load(sys.argv[1]); R=ana.reps(a)
for row in ana.repeatability(a,R):
    print(f'reps {row[0]}->{row[1]} (path offset {row[2]:.3f} mm)')
    for t in row[3:]: print('   LP %6g Hz: corr %.2f  rms %.3f  repeatable %.3f  non-repeatable %.3f' % t)
