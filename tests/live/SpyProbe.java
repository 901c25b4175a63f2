// SpyProbe: runs lcm-spy (lcm.spy.Spy, the same main the lcm-spy script starts) in this JVM,
// waits, then reads lcm-spy's own channel table off its window and prints one line per row:
//   ROW <channel> <type column> <messages received> <undecodable>
// The type column is the class name lcm-spy found for the channel's fingerprint in the types jar
// on the class path, or "?? <fingerprint>" when it has none: tests/live/test_spy.py checks it.
//   java -cp LCM_JARS:TYPES_JAR:DIR SpyProbe SECONDS [lcm-spy options]
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.util.Arrays;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
    static JTable find(Component c) {
        if (c instanceof JTable) {
            return (JTable) c;
        }
        if (c instanceof Container) {
            for (Component k : ((Container) c).getComponents()) {
                JTable t = find(k);
                if (t != null) {
                    return t;
                }
            }
        }
        return null;
    }

    public static void main(String[] args) throws Exception {
        if (args.length < 1) {
            System.err.println("usage: SpyProbe SECONDS [lcm-spy options]");
            System.exit(2);
        }
        final double seconds = Double.parseDouble(args[0]);
        lcm.spy.Spy.main(Arrays.copyOfRange(args, 1, args.length));
        Thread.sleep((long) (seconds * 1000.0));
        final int[] rows = {-1};
        SwingUtilities.invokeAndWait(() -> {
            for (Frame f : Frame.getFrames()) {
                JTable t = find(f);
                if (t == null) {
                    continue;
                }
                TableModel m = t.getModel();
                rows[0] = m.getRowCount();
                for (int r = 0; r < m.getRowCount(); r++) {
                    System.out.println("ROW\t" + m.getValueAt(r, 0) + "\t" + m.getValueAt(r, 1) + "\t"
                                       + String.valueOf(m.getValueAt(r, 2)).trim() + "\t"
                                       + String.valueOf(m.getValueAt(r, 7)).trim());
                }
            }
        });
        System.out.println(rows[0] < 0 ? "NO-TABLE" : "ROWS\t" + rows[0]);
        System.out.flush();
        System.exit(rows[0] < 0 ? 1 : 0);
    }
}
